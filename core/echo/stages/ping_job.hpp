#pragma once
// One ping's job as the engine's stages see it (DESIGN §4; docs/model.md "Engine stages").
//
// The engine (core/echo/engine.cpp) turns a PingInput and a channel into a PingJob: the geometry of
// the beam over the seabed, the channel's and sediment's tables, the receiver's TVG and the echo
// and noise buffers. Each stage of the scene (core/echo/stages/assembly.cpp, the one list) then adds
// its part to the buffers, in the list's order; the engine's receiver turns them into displayed
// samples. A stage is built once per scene (its constant tables: schools, point targets) and is
// const afterwards: what changes from ping to ping belongs to the job, and what lasts from ping to
// ping for one ship (the drop-out burst) to the ship's EchoShipState, carried by the ship's ShipRng.

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/chart/depth_source.hpp"
#include "core/echo/echo_config.hpp"
#include "core/echo/footprint.hpp"
#include "core/echo/ping.hpp"

namespace echotwin::core::stages {

constexpr double pi = std::numbers::pi;
constexpr double deg = pi / 180.0;
constexpr double db_per_neper_intensity = 10.0 / std::numbers::ln10;  // 10 log10(e)

inline double db_to_lin(double db) { return std::pow(10.0, db / 10.0); }
inline double lin_to_db(double lin) { return 10.0 * std::log10(std::max(lin, 1e-30)); }
inline bool finite(double v) { return std::isfinite(v); }
inline double finite_or(double v, double fallback) { return std::isfinite(v) ? v : fallback; }
inline double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// Backscatter of one sediment at one frequency on the footprint grid, plus |R(90 deg)|.
struct SedimentTable {
  std::string name;
  double frequency_hz = 0.0;
  std::vector<float> sigma;          ///< linear sigma_b on the incidence grid
  double normal_reflection = 0.3;    ///< |R| at normal incidence (multiples)
  double roughness_gamma = 0.0;      ///< Jackson roughness spectrum exponent gamma2 (0: a plane)
  double roughness_w2_cm4 = 0.0;     ///< ... and strength w2 (cm^4 at h0 = 1 cm)
};

/// Per (frequency, beam width): everything that does not change from ping to ping.
struct ChannelTables {
  double frequency_hz = 0.0;
  double beam_width_deg = 0.0;
  double ka = 0.0;
  double psi_sr = 0.0;               ///< equivalent two-way beam angle
  double di_db = 0.0;
  std::shared_ptr<const FootprintTable> footprint;
  /// One sediment's table at this channel's frequency, built once on first use (call_once: a
  /// second ship asking while it is built waits for it; asking for another sediment does not).
  struct SedimentSlot {
    std::once_flag once;
    std::shared_ptr<const SedimentTable> table;
  };
  mutable std::mutex sediments_mutex;  ///< guards the map, not the building
  mutable std::map<std::string, std::shared_ptr<SedimentSlot>> sediments;  ///< by canonical name
};

/// A ping's geometry (true metres, earth frame north, east, down, origin at the transducer face).
struct Geometry {
  bool has_seabed = false;
  double depth_below_transducer_m = 0.0;  ///< vertical H
  double perpendicular_m = 0.0;           ///< P = H cos(slope)
  double tilt_rad = 0.0;                  ///< beam axis against the seabed normal
  double axis[3] = {0, 0, 1};             ///< beam axis unit vector
  double normal[3] = {0, 0, 1};           ///< unit vector from the transducer to the plane
  double cos_vertical = 1.0;              ///< axis against the vertical
};

/// The beam axis from roll, pitch and heading; the seabed plane from the chart's depth and slope.
Geometry geometry_of(const PingInput& in);

/// One ping's working buffers and constants.
struct Work {
  const ChannelTables* ct = nullptr;
  const SedimentTable* sed = nullptr;
  double c_true = 1500.0, c_set = 1500.0;
  double alpha_db_per_m = 0.0;
  double pulse_m = 0.2;           ///< c tau / 2, true metres
  double rise_m = 0.0;            ///< transducer rise length Q c / (2 pi f), true metres
  double receiver_m = 0.0;        ///< receiver smoothing c / (2 B), true metres (0: wide band)
  double step_dev_m = 0.05;       ///< sample step, device metres
  double start_dev_m = 0.0;       ///< centre of sample 0, device metres
  double true_per_dev = 1.0;      ///< true metres per device metre
  double sv_norm = 1.0;           ///< c tau psi / 2: intensity re SL -> displayed Sv (linear)
  std::size_t n = 0;
  std::vector<double> echo;       ///< coherent-or-mean echo (linear displayed Sv, before gain)
  std::vector<double> noise;      ///< mean noise (linear displayed Sv)
  /// True range (m) of sample k's centre; a, b its cell's ends.
  double cell_true(std::size_t k, double& a, double& b) const {
    const double c = start_dev_m + static_cast<double>(k) * step_dev_m;
    a = (c - 0.5 * step_dev_m) * true_per_dev;
    b = (c + 0.5 * step_dev_m) * true_per_dev;
    return c * true_per_dev;
  }
  bool tvg_on = true;             ///< the device's TVG switch (ChannelSettings::tvg)
  double tvg_max_db = 120.0;      ///< the TVG's range (ReceiverConfig::tvg_max_db)
  std::vector<double> tvg_tab;    ///< per-sample TVG / sv_norm, built once per ping
  /// Per sample, the TVG in force over the full 20 log R + 2 alpha R law (1 with TVG on inside its
  /// range, less beyond it or with TVG off). Contributions given as the level they display under
  /// the full law (a layer's Sv, another sounder's pulse) are scaled by it, so that every
  /// contribution gets the same TVG as the bottom and the noise.
  std::vector<double> tvg_share;
  /// 20 log R + 2 alpha R TVG (R the device range of the sample's centre, >= 0.5 m), held at
  /// tvg_max_db beyond its range, divided by sv_norm: received intensity re SL -> displayed Sv.
  void build_tvg();
  double tvg(std::size_t k) const { return tvg_tab[k]; }
  /// A point echo (fish, wreck) of sigma_bs * b^4 at a true slant range: intensity re SL
  /// sigma r^-4 10^(-2 alpha r/10) over one pulse length, cell-averaged, into echo.
  void add_point_echo(double range_true_m, double sigma_bs_b4);
};

/// Everything one ping's stages share: the input, the sanitised channel, the ship's generator
/// and state, and the buffers. Built by the engine (make_ping_job), filled by the stages in order.
struct PingJob {
  const EchoConfig& config;
  const PingInput& in;
  ChannelSettings ch;           ///< sanitised (clamped to what a device can do)
  ShipRng& rng;                 ///< the ship's generator: every per-ping draw
  EchoShipState& ship;          ///< what lasts from ping to ping for this ship (rng.echo)
  Ping& out;
  Geometry g;
  Work w;
  double zt = 0.0;              ///< transducer face below the surface (m), as given
  double cos_v = 1.0;           ///< the beam axis against the vertical, >= 0.05
  /// L3's coherent bottom, kept apart so that L2's speckle is not laid on it twice (speckle stage).
  std::vector<double> coherent_part;
  /// Contributions the speckle does not touch (another sounder's pulses), linear displayed Sv,
  /// added by the receiver after echo + noise; empty when none.
  std::vector<double> unspeckled;
};

/// One stage of the pipeline: built once per scene from its config, const afterwards.
class PingStage {
 public:
  virtual ~PingStage() = default;
  /// Adds this stage's part to the job. Never throws; keeps every buffer finite.
  virtual void run(PingJob& job) const = 0;
};

/// What a stage is built from: the scene's echo config and the engine's setup (charts' point
/// targets, the world's seed).
struct StageContext {
  const EchoConfig& config;
  const std::vector<PointTarget>& point_targets;
  std::uint64_t seed = 0;
};

}  // namespace echotwin::core::stages

namespace echotwin::core::stages {

/// The hash behind every feature fixed in the world (speckle nodes, L3's seabed, single fish).
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// The hash of one cell (ix, iy) of an earth-fixed grid under a feature's salt: the chain every
/// world-fixed draw (single fish, speckle nodes) starts from, a pure function of the seed.
inline std::uint64_t world_cell_hash(std::uint64_t seed, std::uint64_t salt, long long ix, long long iy) {
  std::uint64_t h = splitmix64(seed ^ salt);
  h = splitmix64(h ^ static_cast<std::uint64_t>(ix));
  return splitmix64(h ^ static_cast<std::uint64_t>(iy));
}

/// A hash's top 53 bits as a uniform variate in [0, 1).
inline double unit_of(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1p-53; }

/// ... and in (0, 1): safe under a logarithm.
inline double open_unit_of(std::uint64_t h) { return (static_cast<double>(h >> 11) + 0.5) * 0x1p-53; }

/// A standard normal variate from two hashes (Box-Muller: sqrt(-2 ln u1) cos(2 pi u2)).
inline double normal_of(std::uint64_t h1, std::uint64_t h2) {
  return std::sqrt(-2.0 * std::log(open_unit_of(h1))) * std::cos(2.0 * pi * unit_of(h2));
}

/// Exponential (Rayleigh-intensity) variate with mean 1 from the ship's generator.
inline double exp1(ShipRng& rng) {
  std::exponential_distribution<double> e(1.0);
  return e(rng);
}

}  // namespace echotwin::core::stages
