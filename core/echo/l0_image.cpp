#include "core/echo/l0_image.hpp"

#include <algorithm>
#include <cmath>

#include "core/scene/json_reader.hpp"
#include "core/seabed/display_alpha.hpp"
#include "core/seabed/jackson.hpp"
#include "core/seabed/sediment.hpp"

namespace echotwin::core {

namespace {

// Below this opacity the band is not drawn at all (20 log10 would reach -80 dB).
constexpr double min_opacity = 1e-4;
// Poisson means are capped so the inversion loop stays short and e^-lambda stays normal.
constexpr double max_dots_per_ping = 500.0;

int poisson(double lambda, ShipRng& rng) {
  lambda = std::clamp(lambda, 0.0, max_dots_per_ping);
  if (lambda <= 0.0) return 0;
  // Inversion (Knuth): one uniform draw per ping, the same on every platform.
  const double u = uniform01(rng);
  double p = std::exp(-lambda), s = p;
  int k = 0;
  while (u > s && k < 4 * static_cast<int>(max_dots_per_ping)) {
    ++k;
    p *= lambda / k;
    s += p;
  }
  return k;
}

L0Segment parse_segment(JsonReader r) {
  L0Segment s;
  s.min_fraction = r.required_number("min_fraction", 0.0, 1.0);
  s.max_fraction = r.required_number("max_fraction", 0.0, 1.0);
  if (s.max_fraction < s.min_fraction) r.fail("max_fraction", "must not be below min_fraction");
  s.level_db = r.required_number("level_db", -200.0, 50.0);
  r.reject_unknown();
  return s;
}

}  // namespace

L0ImageConfig parse_l0_image_config(JsonReader& r) {
  L0ImageConfig c;
  if (r.has("segments")) {
    const auto& v = r.raw("segments");
    const std::string ptr = r.pointer_of("segments");
    if (!v.is_array() || v.size() != 3)
      throw SceneError(r.file(), ptr, "expected three segments (upper, middle, lower), as the seed's §2.3");
    for (std::size_t i = 0; i < 3; ++i) c.segments[i] = parse_segment(JsonReader(v[i], r.file(), ptr + "/" + std::to_string(i)));
  }
  c.background_db = r.number("background_db", c.background_db, -200.0, 0.0);
  c.gain_db_per_step = r.number("gain_db_per_step", c.gain_db_per_step, 0.0, 20.0);
  c.stretch_at_gain0 = r.number("stretch_at_gain0", c.stretch_at_gain0, 0.0, 10.0);
  c.stretch_per_gain_step = r.number("stretch_per_gain_step", c.stretch_per_gain_step, 0.0, 10.0);
  c.speckle_dots_at_gain9 = r.number("speckle_dots_at_gain9", c.speckle_dots_at_gain9, 0.0, max_dots_per_ping);
  c.speckle_level_db = r.number("speckle_level_db", c.speckle_level_db, -200.0, 50.0);
  c.grazing_deg = r.number("grazing_deg", c.grazing_deg, 0.0, 90.0);
  c.default_sediment = r.string("default_sediment", c.default_sediment);
  if (!find_sediment(c.default_sediment))
    r.fail("default_sediment", "unknown sediment '" + c.default_sediment + "' (echotwin model sediments lists them)");
  if (r.has("noise")) {
    const auto& v = r.raw("noise");
    const std::string ptr = r.pointer_of("noise");
    if (!v.is_array()) throw SceneError(r.file(), ptr, "expected an array of noise sources");
    for (std::size_t i = 0; i < v.size(); ++i) {
      JsonReader n(v[i], r.file(), ptr + "/" + std::to_string(i));
      L0NoiseSource s;
      s.name = n.string("name", "noise");
      s.from_m = n.number("from_m", s.from_m, 0.0, 20000.0);
      s.to_m = n.number("to_m", s.to_m, 0.0, 20000.0);
      if (s.to_m < s.from_m) n.fail("to_m", "must not be above from_m");
      s.mu_m = n.number("mu_m", s.mu_m, -20000.0, 20000.0);
      s.sigma_m = n.number("sigma_m", s.sigma_m, 1e-3, 20000.0);
      s.pixels = static_cast<int>(n.number("pixels", s.pixels, 0.0, 100000.0));
      s.per_ping_probability = n.number("per_ping_probability", s.per_ping_probability, 0.0, 1.0);
      s.level_db = n.number("level_db", s.level_db, -200.0, 50.0);
      s.scale_with_gain = n.boolean("scale_with_gain", s.scale_with_gain);
      n.reject_unknown();
      c.noise.push_back(s);
    }
  }
  r.reject_unknown();
  return c;
}

double l0_gain_stretch(const L0ImageConfig& config, int gain) {
  return config.stretch_at_gain0 + std::clamp(gain, 0, 9) * config.stretch_per_gain_step;
}

int gaussian_weighted_row(int g1, int g2, double mu, double sigma, double r) {
  if (g2 < g1) std::swap(g1, g2);
  if (!(sigma > 0.0)) sigma = 1.0;
  // Step 2: the total weight G0 over [g1, g2] ...
  const auto weight = [&](int g) {
    const double z = (g - mu) / sigma;
    return std::exp(-0.5 * z * z) / (sigma * std::sqrt(2.0 * std::numbers::pi));
  };
  double g0 = 0.0;
  for (int g = g1; g <= g2; ++g) g0 += weight(g);
  if (!(g0 > 0.0)) return std::clamp(static_cast<int>(std::lround(mu)), g1, g2);  // all weights underflow
  // ... then step 3: the first row where the accumulated share G1/G0 passes r.
  double g1w = 0.0;
  for (int g = g1; g <= g2; ++g) {
    g1w += weight(g);
    if (r < g1w / g0) return g;
  }
  return g2;
}

L0ImageEngine::L0ImageEngine(L0ImageConfig config) : config_(std::move(config)) {}

double L0ImageEngine::sediment_opacity(const std::string& sediment) {
  const std::string& name = sediment.empty() || !find_sediment(sediment) ? config_.default_sediment : sediment;
  if (auto it = opacity_.find(name); it != opacity_.end()) return it->second;
  double opacity = 0.0;
  if (const Sediment* s = find_sediment(name)) {
    // The alpha law was fitted at 50 kHz (display_alpha.hpp); the seed gives one alpha per sediment,
    // whatever the channel, so every channel reads it there.
    auto m = JacksonModel::create(s->params, display_alpha_frequency_hz);
    if (m) opacity = 1.0 - display_alpha_percent(m->sb_db(config_.grazing_deg)) / 100.0;
  }
  opacity = std::clamp(opacity, 0.0, 1.0);
  opacity_.emplace(name, opacity);
  return opacity;
}

std::optional<double> l0_drawn_depth_m(const PingInput& input, const ChannelSettings& settings) {
  if (!input.seabed_depth_below_surface_m) return std::nullopt;
  const double d = *input.seabed_depth_below_surface_m - input.transducer_depth_m;
  if (!(d > 0.0) || !std::isfinite(d)) return std::nullopt;
  // Seed §3.1, Fig. 5: the roll tilts the beam axis, the sounder reads D / cos(roll). Past 89 deg
  // the beam no longer meets the bottom in any useful sense; clamp so the result stays finite.
  const double roll = std::min(std::abs(input.roll_deg), 89.0);
  const double c_true = input.water.true_sound_speed_mps > 0.0 ? input.water.true_sound_speed_mps : 1500.0;
  const double c_set = settings.sound_speed_setting_mps > 0.0 ? settings.sound_speed_setting_mps : 1500.0;
  return d / std::cos(deg_to_rad(roll)) * c_set / c_true;
}

Ping L0ImageEngine::ping(const PingInput& input, const ChannelSettings& settings, ShipRng& rng) {
  Ping p;
  p.number = input.ping_number;
  p.t_s = input.t_s;
  p.fidelity = Fidelity::l0;
  p.settings = settings;
  p.transducer = input.transducer;
  p.roll_deg = input.roll_deg;
  p.pitch_deg = input.pitch_deg;
  p.heave_m = input.heave_m;
  p.sediment = input.sediment.empty() ? config_.default_sediment : input.sediment;

  const std::size_t n = std::max<std::size_t>(settings.samples, 1);
  const double range = settings.range_m > 0.0 ? settings.range_m : 1.0;
  p.range_start_m = settings.shift_m;
  p.range_step_m = range / static_cast<double>(n);
  p.samples_db.assign(n, static_cast<float>(config_.background_db));
  const int gain = std::clamp(settings.gain, 0, 9);
  const double gain_db = (gain - 5) * config_.gain_db_per_step;
  p.gain_db = gain_db;
  const int last = static_cast<int>(n) - 1;

  const auto row_of = [&](double r_m) { return (r_m - p.range_start_m) / p.range_step_m; };
  const auto put = [&](int row, double level_db) {
    if (row < 0 || row > last) return;
    float& s = p.samples_db[static_cast<std::size_t>(row)];
    s = std::max(s, static_cast<float>(level_db));
  };
  const auto clamp_row = [&](double row) {
    // Far outside the window the row only needs to stay outside it (and inside int).
    return static_cast<int>(std::lround(std::clamp(row, -2.0, static_cast<double>(n) + 2.0)));
  };

  // The bottom band (seed §2.3, §3.1): three segments of random length, each starting where the one
  // above ends. The lengths are always drawn, so the random sequence does not depend on the depth.
  p.true_depth_below_transducer_m = l0_drawn_depth_m(input, settings);
  const double stretch = l0_gain_stretch(config_, gain);
  std::array<double, 3> length_m{};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& seg = config_.segments[i];
    length_m[i] = (seg.min_fraction + uniform01(rng) * (seg.max_fraction - seg.min_fraction)) * range * stretch;
  }
  if (p.true_depth_below_transducer_m) {
    const double opacity = sediment_opacity(input.sediment);
    if (opacity > min_opacity) {
      const double shade_db = 20.0 * std::log10(opacity);
      double top_m = *p.true_depth_below_transducer_m;
      for (std::size_t i = 0; i < 3; ++i) {
        const int y0 = clamp_row(row_of(top_m));
        // At least one pixel per segment, so a thin band at a long range still shows.
        const int y1 = std::max(y0 + 1, clamp_row(row_of(top_m + length_m[i])));
        const double level = config_.segments[i].level_db + shade_db + gain_db;
        // One display column: the line runs from the segment's start to the pixel before its end
        // (the next segment owns the end point, "the starting point of the lower substrate connects
        // to the endpoint of the substrate above it").
        bresenham_line(0, y0, 0, y1 - 1, [&](int, int y) { put(y, level); });
        top_m += length_m[i];
      }
    }
  }

  // Environmental noise sources (seed §2.2.1): rows drawn with Gaussian weights.
  for (const auto& src : config_.noise) {
    const bool shows = uniform01(rng) < src.per_ping_probability;
    if (!shows) continue;
    const int g1 = std::clamp(clamp_row(row_of(src.from_m)), 0, last);
    const int g2 = std::clamp(clamp_row(row_of(src.to_m)), 0, last);
    if (row_of(src.to_m) < 0.0 || row_of(src.from_m) > last) continue;  // entirely off the window
    const double mu = row_of(src.mu_m);
    const double sigma = std::max(src.sigma_m / p.range_step_m, 1e-3);
    const int count = src.scale_with_gain ? static_cast<int>(std::lround(src.pixels * gain / 5.0)) : src.pixels;
    for (int k = 0; k < count; ++k) put(gaussian_weighted_row(g1, g2, mu, sigma, uniform01(rng)), src.level_db + gain_db);
  }

  // Reverberation (seed §2.2.2): speckle dots anywhere in the column, amplitude Rayleigh with mode 1
  // (a = sqrt(-2 ln(1 - u))); more dots at higher gain.
  const double lambda = config_.speckle_dots_at_gain9 * (gain / 9.0) * (gain / 9.0);
  const int dots = poisson(lambda, rng);
  for (int k = 0; k < dots; ++k) {
    const int row = std::min(static_cast<int>(uniform01(rng) * static_cast<double>(n)), last);
    const double a = std::sqrt(-2.0 * std::log1p(-uniform01(rng)));
    put(row, config_.speckle_level_db + 20.0 * std::log10(std::max(a, 1e-6)) + gain_db);
  }
  return p;
}

Ping make_l0_ping(const EchoConfig& config, const PingInput& input, const ChannelSettings& settings, ShipRng& rng) {
  // One engine per (default sediment, gain step) per thread: the alpha cache needs no lock, and the
  // random sequence depends only on rng.
  thread_local std::map<std::pair<std::string, double>, L0ImageEngine> engines;
  const auto key = std::make_pair(config.default_sediment, config.gain_step_db);
  auto it = engines.find(key);
  if (it == engines.end()) {
    L0ImageConfig c;
    if (find_sediment(config.default_sediment)) c.default_sediment = config.default_sediment;
    c.gain_db_per_step = config.gain_step_db;
    it = engines.emplace(key, L0ImageEngine(c)).first;
  }
  return it->second.ping(input, settings, rng);
}

}  // namespace echotwin::core
