#pragma once
// Fidelity L0 (DESIGN §4): the seed paper's image method (Li et al. 2024, J. Mar. Sci. Eng. 12,
// 1762, §2.2-§3.3). No sonar equation: one ping is one display column, drawn as
//  - the bottom band: three segments of random length (upper, middle, lower, §2.3 and §3.1), each
//    starting where the one above ends, drawn with Bresenham's line algorithm (§2.3, Fig. 2), from
//    strong (upper) to weak (lower);
//  - the band's shade from the seed's sediment alpha (§3.2): S_b of the Jackson model at the
//    beam's grazing angle (60 deg, §3.2) mapped to a transparency (core/seabed/display_alpha.hpp);
//  - environmental noise sources (bubbles, another ship, fish) as pixels whose vertical position is
//    drawn with Gaussian weights by the weight-accumulation steps of §2.2.1;
//  - reverberation as randomly placed speckle dots of Rayleigh-distributed amplitude (§2.2.2);
//  - gain 0-9 stretching the band and raising the number of noise dots (§3.3.1);
//  - roll: the depth drawn is D / cos(roll) (§3.1, Fig. 5).
//
// The seed draws screen pixels; here a pixel is one sample of the Ping, and a pixel's shade is a
// level in dB on the engine's displayed-Sv scale (core/echo/engine.hpp: gain 5 = 0 dB gain offset),
// with the band's levels placed where an L1 bottom echo shows, so the same renderer (core/render)
// and the same palette window draw every fidelity level. The seed publishes no segment intervals, noise counts or gain law;
// the defaults below are our choices, named as such. Every random draw goes through the ship's
// generator, so a seed reproduces the figures bit for bit.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/echo/echo_config.hpp"
#include "core/echo/ping.hpp"

namespace echotwin::core {

class JsonReader;

/// One of the three bottom segments (seed §2.3): its length is uniform in
/// [min_fraction, max_fraction] of the displayed range (times the gain stretch), drawn at level_db.
struct L0Segment {
  double min_fraction = 0.0;
  double max_fraction = 0.0;
  double level_db = 0.0;
  friend bool operator==(const L0Segment&, const L0Segment&) = default;
};

/// An environmental noise source of the seed's §2.2.1: in a ping where it shows (probability
/// per_ping_probability), `pixels` samples between from_m and to_m (range, m) are set to level_db,
/// each row chosen with the Gaussian weight N(mu_m, sigma_m^2) by weight accumulation.
struct L0NoiseSource {
  std::string name;            ///< what it stands for ("bubbles", "interference", "fish", ...)
  double from_m = 0.0;         ///< rows considered: [from_m, to_m] (range as the device measures)
  double to_m = 10.0;
  double mu_m = 2.0;           ///< Gaussian mean (m)
  double sigma_m = 1.0;        ///< Gaussian standard deviation (m)
  int pixels = 20;             ///< pixels drawn per ping when the source shows
  double per_ping_probability = 1.0;
  double level_db = -35.0;
  bool scale_with_gain = true; ///< more pixels at higher gain (the seed's "generating noise dots")
  friend bool operator==(const L0NoiseSource&, const L0NoiseSource&) = default;
};

/// Scene key "l0_image" (docs/scene.md). Defaults: our choices (the seed gives no numbers).
struct L0ImageConfig {
  std::array<L0Segment, 3> segments{{{0.006, 0.012, -12.0}, {0.010, 0.020, -20.0}, {0.015, 0.040, -30.0}}};
  double background_db = -120.0;           ///< empty water (below any palette's lowest colour)
  double gain_db_per_step = 3.0;           ///< level change per gain step about gain 5 (acoustics.md §1.9: 3-4 dB)
  double stretch_at_gain0 = 0.25;          ///< band length factor at gain 0 ...
  double stretch_per_gain_step = 0.15;     ///< ... plus this per step (1.0 at gain 5, 1.6 at gain 9)
  double speckle_dots_at_gain9 = 8.0;      ///< mean Rayleigh speckle dots per ping at gain 9, ~ (gain/9)^2
  double speckle_level_db = -45.0;         ///< level of a dot of Rayleigh amplitude 1 (the mode)
  /// The grazing angle S_b is read at (degrees): the seed's beam "pitch angle" of 60 deg (§3.2);
  /// its Figs. 9 and 10 set 0, 30, 60 and 90 deg.
  double grazing_deg = 60.0;
  std::string default_sediment = "medium-sand";  ///< when the chart names none
  std::vector<L0NoiseSource> noise;
  friend bool operator==(const L0ImageConfig&, const L0ImageConfig&) = default;
};

/// Parses the scene's "l0_image" object (strict: unknown keys throw SceneError).
L0ImageConfig parse_l0_image_config(JsonReader& r);

/// Gain stretch of the band (seed §3.3.1): stretch_at_gain0 + gain * stretch_per_gain_step.
double l0_gain_stretch(const L0ImageConfig& config, int gain);

/// The seed's Gaussian-weighted row choice (§2.2.1 steps 1-3): r in [0, 1); rows g1..g2 weighted by
/// N(mu, sigma^2); returns the first row whose accumulated weight share exceeds r.
int gaussian_weighted_row(int g1, int g2, double mu, double sigma, double r);

/// Bresenham's line from (x0, y0) to (x1, y1) (seed §2.3, every octant): plot(x, y) per pixel.
template <class Plot>
void bresenham_line(int x0, int y0, int x1, int y1, Plot&& plot) {
  const int dx = x1 > x0 ? x1 - x0 : x0 - x1;
  const int dy = y1 > y0 ? y0 - y1 : y1 - y0;  // <= 0
  const int sx = x0 < x1 ? 1 : -1;
  const int sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    plot(x0, y0);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) { err += dy; x0 += sx; }
    if (e2 <= dx) { err += dx; y0 += sy; }
  }
}

/// Uniform double in [0, 1) from the top 53 bits of one draw: the same on every platform
/// (std::uniform_real_distribution is implementation-defined).
inline double uniform01(ShipRng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Makes L0 pings. Keeps the sediment alphas it has computed (one Jackson evaluation per sediment).
class L0ImageEngine {
 public:
  explicit L0ImageEngine(L0ImageConfig config = {});

  /// One ping (one display column) at the settings' range, shift, gain and sample count.
  Ping ping(const PingInput& input, const ChannelSettings& settings, ShipRng& rng);

  /// Opacity in [0, 1] of the band for a sediment: 1 - alpha/100, alpha from S_b at the config's
  /// grazing angle and the alpha fit's frequency (display_alpha.hpp). Unknown names: the default.
  double sediment_opacity(const std::string& sediment);

  const L0ImageConfig& config() const { return config_; }

 private:
  L0ImageConfig config_;
  std::map<std::string, double> opacity_;
};

/// The depth the seed's L0 draws (m below transducer, as the device measures it): the vertical
/// depth D under the transducer over cos(roll), scaled by the device's sound-speed setting over the
/// true one; nullopt without seabed or with the transducer at or below it.
std::optional<double> l0_drawn_depth_m(const PingInput& input, const ChannelSettings& settings);

/// The engine's L0 hook (core/echo/engine.hpp): the default L0ImageConfig with the scene's
/// default sediment and gain step from the EchoConfig. Thread-safe; the sediment alphas are cached
/// once per process. A scene's "l0_image" parameters need an L0ImageEngine (echotwin render uses one).
Ping make_l0_ping(const EchoConfig& config, const PingInput& input, const ChannelSettings& settings, ShipRng& rng);

}  // namespace echotwin::core
