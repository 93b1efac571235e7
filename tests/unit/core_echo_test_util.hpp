#pragma once
// Helpers shared by the echo-engine tests: a flat-sea ping input, an L1 engine, and envelope
// measurements (peak, leading edge at -20 dB, -10 dB extent) on a ping's samples.

#include <cmath>
#include <optional>
#include <vector>

#include "core/echo/engine.hpp"

namespace echotwin::core::testing {

inline PingInput flat_input(double depth_below_transducer_m, double transducer_depth_m = 0.0) {
  PingInput in;
  in.transducer = {43.0, 5.0};
  in.transducer_depth_m = transducer_depth_m;
  in.seabed_depth_below_surface_m = depth_below_transducer_m + transducer_depth_m;
  in.water.true_sound_speed_mps = 1500.0;
  return in;
}

inline ChannelSettings channel(double f_hz, double beam_deg, double tau_s, double shift_m, double range_m, std::size_t n) {
  ChannelSettings c;
  c.frequency_hz = f_hz;
  c.beam_width_deg = beam_deg;
  c.pulse_length_s = tau_s;
  c.shift_m = shift_m;
  c.range_m = range_m;
  c.samples = n;
  c.sound_speed_setting_mps = 1500.0;
  return c;
}

struct Envelope {
  double peak_m = 0, peak_db = -1e9;
  double leading_edge_m = 0;     ///< first crossing of peak - 20 dB
  double minus10_first_m = 0, minus10_last_m = 0;
  double extent10_m() const { return minus10_last_m - minus10_first_m; }
};

/// Crossing positions interpolated in dB between sample centres.
inline Envelope measure(const Ping& p, std::size_t from = 0, std::size_t to = static_cast<std::size_t>(-1)) {
  Envelope e;
  const auto& s = p.samples_db;
  to = std::min(to, s.size());
  std::size_t kp = from;
  for (std::size_t k = from; k < to; ++k)
    if (s[k] > e.peak_db) e.peak_db = s[k], kp = k;
  auto r = [&](double k) { return p.range_start_m + k * p.range_step_m; };
  e.peak_m = r(static_cast<double>(kp));
  auto back = [&](double thr) {
    std::size_t k = kp;
    while (k > from && s[k - 1] >= thr) --k;
    if (k == from) return r(static_cast<double>(k));
    return r(static_cast<double>(k) - (s[k] - thr) / (s[k] - s[k - 1]));
  };
  auto fwd = [&](double thr) {
    std::size_t k = kp;
    while (k + 1 < to && s[k + 1] >= thr) ++k;
    if (k + 1 >= to) return r(static_cast<double>(k));
    return r(static_cast<double>(k) + (s[k] - thr) / (s[k] - s[k + 1]));
  };
  e.leading_edge_m = back(e.peak_db - 20.0);
  e.minus10_first_m = back(e.peak_db - 10.0);
  e.minus10_last_m = fwd(e.peak_db - 10.0);
  return e;
}

/// The acoustics.md §1.6 check configuration: L1, analytic Kirchhoff-Gaussian + Lambert law, no
/// multiples, c = 1500 m/s.
inline EchoConfig reference_config() {
  EchoConfig c;
  c.fidelity = Fidelity::l1;
  c.multiples.count = 1;
  c.water.sound_speed_mps = 1500.0;
  c.analytic_backscatter = EchoConfig::AnalyticBackscatter{};
  return c;
}

/// Metres per degree of latitude on the test's sphere (for moving a ping input by metres).
inline constexpr double m_per_deg = 6371000.0 * M_PI / 180.0;

/// The RMS (dB) between the mean intensity of `pings` pings of `engine`, each at a place 20 m (a
/// few footprints) north of the last, and a reference ping, over the reference's samples within
/// 15 dB of its peak; `samples` is how many such samples there were. L3's scatterers are fixed on
/// the seabed, so its pings average to the incoherent mean only over places.
struct MeanOverPlaces {
  double rms_db = 0.0;
  int samples = 0;
};
inline MeanOverPlaces mean_over_places_vs(const Ping& ref, const EchoEngine& engine, const PingInput& in,
                                          const ChannelSettings& ch, ShipRng& rng, int pings) {
  std::vector<double> acc(ch.samples, 0.0);
  for (int i = 0; i < pings; ++i) {
    PingInput at = in;
    at.transducer.lat_deg += 20.0 * i / m_per_deg;
    const Ping p = engine.ping(at, ch, rng);
    for (std::size_t k = 0; k < acc.size(); ++k) acc[k] += std::pow(10.0, p.samples_db[k] / 10.0) / pings;
  }
  const Envelope e = measure(ref);
  MeanOverPlaces r;
  double se = 0.0;
  for (std::size_t k = 0; k < acc.size(); ++k) {
    if (ref.samples_db[k] < e.peak_db - 15.0) continue;
    const double d = 10 * std::log10(acc[k]) - ref.samples_db[k];
    se += d * d, ++r.samples;
  }
  r.rms_db = r.samples > 0 ? std::sqrt(se / r.samples) : 0.0;
  return r;
}

}  // namespace echotwin::core::testing
