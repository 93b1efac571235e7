#include "core/echo/recording_reference.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "core/detection/bottom_detector.hpp"
#include "core/echo/engine.hpp"

namespace echotwin::core {

namespace {

constexpr double c_ek60_mps = 1522.1;                  // the recording's sound speed
constexpr double step_ek60_m = c_ek60_mps * 0.128e-3 / 2.0;  // 4 samples per 0.512 ms pulse
constexpr double m_per_deg = 6371000.0 * 3.14159265358979323846 / 180.0;
// The survey ship was underway (speed not recorded; assumed 10 kn, 0.5 s pings: 2.6 m per ping,
// a fifth of the 13 m footprint), so the speckle of successive pings is partly new.
constexpr double underway_m_per_ping = 10.0 * 1852.0 / 3600.0 * 0.5;

EchoConfig ek60_config(Fidelity f) {
  EchoConfig cfg;
  cfg.fidelity = f;
  cfg.water.sound_speed_mps = c_ek60_mps;
  cfg.water.temperature_c = 20.0;
  cfg.default_sediment = "medium-sand";
  cfg.phenomena.speckle = SpeckleConfig{};
  // B ~ 2.5 / tau, scaled from the EK60's 2.43 kHz at 1.024 ms (acoustics.md §1.5).
  cfg.receiver_bandwidth_hz = 2.5 / 0.512e-3;
  return cfg;
}

ChannelSettings ek60_channel() {
  ChannelSettings ch;
  ch.frequency_hz = 38000;
  ch.beam_width_deg = 12.5;
  ch.pulse_length_s = 0.512e-3;
  ch.source_level_db = 224.0;
  ch.sound_speed_setting_mps = c_ek60_mps;
  ch.samples = 1000;
  ch.range_m = 1000 * step_ek60_m;
  return ch;
}

PingInput flat_input(double depth_below_transducer_m, double transducer_depth_m) {
  PingInput in;
  in.transducer = {43.0, 5.0};
  in.transducer_depth_m = transducer_depth_m;
  in.seabed_depth_below_surface_m = depth_below_transducer_m + transducer_depth_m;
  in.water.true_sound_speed_mps = c_ek60_mps;
  return in;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

RecordingStats load_recording_stats(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the recording's statistics");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  auto num = [&](const char* key) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number()) throw std::runtime_error(path + ": /" + key + " missing or not a number");
    return j[key].get<double>();
  };
  return {num("thickness_10db_median_m"), num("thickness_10db_q25_m"), num("thickness_10db_q75_m"),
          num("peak_below_pick_median_m"), num("speckle_std_db")};
}

RecordingMeasure measure_in_recording_scene(Fidelity f, int bottom_pings, int layer_pings) {
  RecordingMeasure out;
  const ChannelSettings ch = ek60_channel();
  // The bottom echo's shape, with the recording's definitions (scripts/echo_calibration.py): the
  // EK60's pick (its -50 dB backstep: "Backstep Min. Level ... The default value is -50 dB", Simrad
  // ER60 operator manual 850-164692 Rev. B, "Bottom Detection"), the peak within [pick - 1, pick + 3]
  // m, the -10 dB extent about it.
  {
    const EchoEngine engine = EchoEngine::create(ek60_config(f));
    DetectorSettings ds;
    ds.backstep_db = 50.0;
    BottomDetector det(ds);
    ShipRng rng(2015);
    std::vector<double> thickness, offset;
    for (int i = 0; i < bottom_pings; ++i) {
      PingInput in = flat_input(66.2, 5.0);
      in.t_s = 0.5 * i;
      in.transducer.lat_deg += i * underway_m_per_ping / m_per_deg;
      // A ship at sea: the recording shows heave (std 0.16 m, acoustics.md §1.7); roll and pitch of
      // a few degrees come with it (amplitudes assumed, not measured).
      in.heave_m = 0.16 * std::sin(0.9 * i);
      in.transducer_depth_m = 5.0 - in.heave_m;
      in.roll_deg = 3.0 * std::sin(0.37 * i);
      in.pitch_deg = 1.5 * std::cos(0.53 * i);
      const Ping p = engine.ping(in, ch, rng);
      const Detection d = det.update(p);
      if (!d.depth_below_transducer_m) continue;
      const double pick = *d.depth_below_transducer_m;
      const auto& s = p.samples_db;
      auto idx = [&](double r) { return static_cast<std::size_t>(std::max(0.0, (r - p.range_start_m) / p.range_step_m)); };
      std::size_t kp = idx(pick - 1.0);
      for (std::size_t k = idx(pick - 1.0); k < std::min(s.size(), idx(pick + 3.0)); ++k)
        if (s[k] > s[kp]) kp = k;
      std::size_t a = kp, b = kp;
      while (a > 0 && s[a - 1] >= s[kp] - 10.0) --a;
      while (b + 1 < s.size() && s[b + 1] >= s[kp] - 10.0) ++b;
      thickness.push_back(static_cast<double>(b - a + 1) * p.range_step_m);
      offset.push_back(p.range_start_m + static_cast<double>(kp) * p.range_step_m - pick);
    }
    out.picks = static_cast<int>(thickness.size());
    out.thickness_10db_median_m = median(thickness);
    out.peak_below_pick_median_m = median(offset);
  }
  out.layer_speckle_std_db = out.layer_mean_re_sv_db = std::numeric_limits<double>::quiet_NaN();
  if (f == Fidelity::l1 || f == Fidelity::l0) return out;
  // The layer's speckle: residuals about the mean profile over the places, 30-55 m below the
  // surface (scripts/echo_calibration.py), 20 m (1.5 footprints) between places.
  EchoConfig cfg = ek60_config(f);
  VolumeLayer layer;
  layer.depth_m = 42.5;
  layer.thickness_m = 30.0;
  layer.sv_db = -68.0;  // acoustics.md §1.12: diffuse water 30-55 m at 38 kHz
  cfg.phenomena.layers = {layer};
  const EchoEngine engine = EchoEngine::create(cfg);
  ShipRng rng(6);
  std::vector<std::vector<float>> pings;
  double start_m = 0.0, step_m = 0.0;
  for (int i = 0; i < layer_pings; ++i) {
    PingInput in = flat_input(66.2, 5.0);
    in.transducer.lat_deg += i * 20.0 / m_per_deg;
    Ping p = engine.ping(in, ch, rng);
    start_m = p.range_start_m, step_m = p.range_step_m;
    pings.push_back(std::move(p.samples_db));
  }
  double sum2 = 0.0, level = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; !pings.empty() && k < pings.front().size(); ++k) {
    const double r = start_m + static_cast<double>(k) * step_m + 5.0;
    if (r < 30.0 || r >= 55.0) continue;
    double mean = 0.0;
    for (const auto& p : pings) mean += p[k];
    mean /= static_cast<double>(pings.size());
    for (const auto& p : pings) sum2 += (p[k] - mean) * (p[k] - mean), level += std::pow(10.0, p[k] / 10.0), ++count;
  }
  if (count == 0) return out;
  out.layer_speckle_std_db = std::sqrt(sum2 / static_cast<double>(count));
  out.layer_mean_re_sv_db = 10.0 * std::log10(level / static_cast<double>(count)) - layer.sv_db;
  return out;
}

}  // namespace echotwin::core
