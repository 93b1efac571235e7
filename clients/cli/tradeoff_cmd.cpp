// echotwin tradeoff --scene S [--pings N]: for each fidelity level, pings per second on one core and
// the error against L3 (DESIGN §4, docs/performance.md "Echo engine"). The ping: the scene's first
// route waypoint (or the builtin world's origin), its chart depth, slope and sediment, the
// scene's first channel as its device sets it (beam width, source level, pulse length and gain), its
// range scale (or a deeper one when the bottom lies beyond it), 1000 samples, gentle roll.
//
// Columns: level, pings/s (one core), RMS dB of the level's mean envelope against L3's over the
// bottom echo (samples within 20 dB of L3's mean peak), detection bias against L3's mean pick and
// against the geometric truth (cm), and the spread of the picks (cm, standard deviation).
// With --recording (the real EK60 recording's statistics, tests/data/echo/ek60_hac2015_38k_stats.json)
// the second reference: each level's error against the recording in the recording's sounder scene
// (core/echo/recording_reference.hpp): -10 dB thickness, peak below the EK60's pick, layer speckle.

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "clients/cli/command.hpp"
#include "core/chart/chart_stack.hpp"
#include "core/detection/bottom_detector.hpp"
#include "core/echo/engine.hpp"
#include "core/echo/recording_reference.hpp"
#include "core/echo/scene_echo.hpp"
#include "core/scene/scene.hpp"

namespace echotwin::cli {

namespace {

struct TradeoffArgs {
  std::string scene_path;
  int pings = 200;
  std::uint64_t seed = 1;
  std::string recording_path;  ///< the recording's statistics; empty: no second reference
};

struct LevelResult {
  core::Fidelity level;
  double pings_per_s = 0;
  std::vector<double> mean_lin;
  std::vector<double> picks;
  double truth_m = 0;
  double range_start_m = 0, range_step_m = 0;
};

int run_tradeoff(const TradeoffArgs& a) {
  std::optional<core::RecordingStats> recording;
  if (!a.recording_path.empty()) {
    try {
      recording = core::load_recording_stats(a.recording_path);
    } catch (const std::exception& e) {
      std::cerr << "echotwin tradeoff: " << e.what() << "\n";
      return 2;
    }
  }
  core::Scene scene;
  try {
    scene = a.scene_path.empty() ? core::embedded_default_scene() : core::load_scene_file(a.scene_path);
  } catch (const core::SceneError& e) {
    std::cerr << "echotwin tradeoff: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<core::ChartStack> stack;
  try {
    stack = std::make_unique<core::ChartStack>(core::make_chart_stack(scene));
  } catch (const std::exception& e) {
    std::cerr << "echotwin tradeoff: " << e.what() << "\n";
    return 2;
  }
  const core::GeoPoint at = !scene.route.waypoints.empty() ? scene.route.waypoints.front() : scene.charts.front().builtin.origin;
  const auto sample = stack->sample(at);
  if (!sample) {
    std::cerr << "echotwin tradeoff: no chart covers " << at.lat_deg << "," << at.lon_deg << "\n";
    return 2;
  }
  // The ship upright at the point (no heading: the transducer over it), the chart under it, through
  // the wiring the daemon and render share (core/echo/scene_echo.hpp).
  core::ShipPose pose;
  pose.reference = at;
  const core::PingInput in = core::scene_ping_input(scene, *stack, pose, 0.0);
  if (!in.seabed_depth_below_surface_m || !(*in.seabed_depth_below_surface_m > in.transducer_depth_m + 0.5)) {
    std::cerr << "echotwin tradeoff: the water at the scene's first waypoint is too shallow to sound\n";
    return 2;
  }
  // The scene's first channel as its device sets it (core/echo/scene_echo.hpp device_channel: the
  // frequency's beam width and source level, the range scale's pulse length), on a range scale
  // deep enough for the bottom, 1000 samples. No ping schedule (interval 0): the pings compared
  // are independent places, not a time series, so no earlier ping's echo is drawn into them.
  core::DeviceConfig device = scene.device;
  const double depth = *in.seabed_depth_below_surface_m - in.transducer_depth_m;
  if (depth > 0.9 * device.range_m) device.range_m = std::ceil(depth * 1.5 / 10.0) * 10.0;
  device.samples_per_ping = 1000;
  core::ChannelSettings ch =
      core::device_channel(scene.echo, scene.transducer, device, scene.transducer.frequencies_hz.front(), 0.0);
  ch.sound_speed_setting_mps = in.water.true_sound_speed_mps;  // the depth error of a wrong setting is not what is compared

  const double footprint_m = std::max(0.5, 2.0 * depth * std::tan(ch.beam_width_deg * M_PI / 360.0));

  std::vector<LevelResult> results;
  for (core::Fidelity f : {core::Fidelity::l0, core::Fidelity::l1, core::Fidelity::l2, core::Fidelity::l3}) {
    core::EchoConfig cfg = scene.echo;
    cfg.fidelity = f;
    if (f == core::Fidelity::l2 && !cfg.phenomena.speckle) cfg.phenomena.speckle = core::SpeckleConfig{};
    core::EchoEngine engine = [&] {
      try {
        return core::make_scene_engine(cfg, *stack, {ch}, a.seed);
      } catch (const std::invalid_argument& e) {
        std::cerr << "echotwin tradeoff: " << e.what() << "\n";
        throw ExitStatus{2};
      }
    }();
    if (f == core::Fidelity::l0 && engine.config().fidelity != core::Fidelity::l0) continue;  // no L0 stage linked
    LevelResult r;
    r.level = f;
    r.mean_lin.assign(ch.samples, 0.0);
    core::ShipRng rng(a.seed);
    core::BottomDetector det;
    const int n = f == core::Fidelity::l3 ? std::max(20, a.pings / 5) : a.pings;
    double busy_s = 0;
    for (int i = 0; i < n; ++i) {
      core::PingInput pi = in;
      pi.ping_number = static_cast<std::uint64_t>(i);
      pi.t_s = 0.5 * i;
      pi.roll_deg = 3.0 * std::sin(2 * M_PI * pi.t_s / 8.0);
      // One footprint diameter north per ping over the same seabed depth: L2's speckle and L3's
      // scatterers belong to the seabed, so this gives each ping a new realisation (a ship at
      // speed) and the mean envelopes converge; at one place they would not.
      pi.transducer.lat_deg += i * footprint_m / (6371000.0 * M_PI / 180.0);
      const auto t0 = std::chrono::steady_clock::now();
      const core::Ping p = engine.ping(pi, ch, rng);
      busy_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (std::size_t k = 0; k < p.samples_db.size(); ++k) r.mean_lin[k] += std::pow(10.0, (p.samples_db[k] - p.gain_db) / 10.0) / n;
      const auto d = det.update(p);
      if (d.depth_below_transducer_m) r.picks.push_back(*d.depth_below_transducer_m);
      if (p.true_depth_below_transducer_m) r.truth_m = *p.true_depth_below_transducer_m;
      r.range_start_m = p.range_start_m, r.range_step_m = p.range_step_m;
    }
    r.pings_per_s = n / std::max(busy_s, 1e-12);
    results.push_back(std::move(r));
  }
  const LevelResult& ref = results.back();
  // L3's bottom peak, looked for below half the depth: above it a scene's transmission line and
  // ring-down (at the receiver's ceiling, alike at every level) would be the strongest samples.
  std::size_t kp = 0;
  for (std::size_t k = 0; k < ref.mean_lin.size(); ++k) {
    if (ref.range_start_m + (k + 0.5) * ref.range_step_m < 0.5 * depth) continue;
    if (kp == 0 || ref.mean_lin[k] > ref.mean_lin[kp]) kp = k;
  }
  const double peak_db = 10 * std::log10(ref.mean_lin[kp]);
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? NAN : s / v.size();
  };
  const double ref_pick = mean(ref.picks);
  std::cout << "scene: " << scene.name << " at " << at.lat_deg << "," << at.lon_deg << ": depth below transducer "
            << std::fixed << std::setprecision(2) << depth << " m, slope " << in.slope_deg << " deg, sediment '"
            << (sample->sediment.empty() ? scene.echo.default_sediment : sample->sediment) << "', "
            << ch.frequency_hz / 1000 << " kHz, " << ch.beam_width_deg << " deg, SL " << ch.source_level_db
            << " dB, " << ch.pulse_length_s * 1000
            << " ms, range " << ch.range_m << " m, 1000 samples, roll ±3 deg, " << a.pings << " pings (L3: "
            << std::max(20, a.pings / 5) << ")\n";
  std::cout << "| level | pings/s (one core) | envelope RMS vs L3 (dB) | detection bias vs L3 (cm) | bias vs truth (cm) | spread (cm) | detected |";
  if (recording)
    std::cout << " -10 dB thickness vs recording (m) | peak below pick vs recording (m) | layer speckle std vs recording (dB) |";
  std::cout << "\n|---|---|---|---|---|---|---|" << (recording ? "---|---|---|" : "") << "\n";
  for (const auto& r : results) {
    double se = 0;
    int cnt = 0;
    // The bottom echo: L3's mean within 20 dB of its peak, from one metre before the peak on.
    for (std::size_t k = 0; k < ref.mean_lin.size(); ++k) {
      const double l3 = 10 * std::log10(std::max(ref.mean_lin[k], 1e-30));
      if (l3 < peak_db - 20.0 || k + 50 < kp) continue;
      const double d = 10 * std::log10(std::max(r.mean_lin[k], 1e-30)) - l3;
      se += d * d, ++cnt;
    }
    const double m = mean(r.picks);
    double var = 0;
    for (double x : r.picks) var += (x - m) * (x - m);
    const double spread = r.picks.size() > 1 ? std::sqrt(var / (r.picks.size() - 1)) : NAN;
    std::cout << "| " << core::fidelity_name(r.level) << " | " << std::setprecision(0) << r.pings_per_s << " | "
              << std::setprecision(2) << (cnt ? std::sqrt(se / cnt) : NAN) << " | " << std::setprecision(1)
              << 100 * (m - ref_pick) << " | " << 100 * (m - r.truth_m) << " | " << 100 * spread << " | " << r.picks.size()
              << " |";
    if (recording) {
      if (r.level == core::Fidelity::l0) {
        std::cout << " – | – | – |";  // L0 draws an image, not dB
      } else {
        // The recording's pings: 315; L3 takes half (its cost), the layer 200 places at every level.
        const core::RecordingMeasure rm = core::measure_in_recording_scene(r.level, r.level == core::Fidelity::l3 ? 150 : 300, 200);
        auto signed3 = [](double v) {
          std::ostringstream o;
          o << std::showpos << std::fixed << std::setprecision(3) << v;
          return o.str();
        };
        std::cout << " " << std::setprecision(3) << rm.thickness_10db_median_m << " ("
                  << signed3(rm.thickness_10db_median_m - recording->thickness_10db_median_m) << ") | "
                  << rm.peak_below_pick_median_m << " (" << signed3(rm.peak_below_pick_median_m - recording->peak_below_pick_median_m)
                  << ") | ";
        if (std::isnan(rm.layer_speckle_std_db)) std::cout << "no layer, no speckle (L2 phenomena) |";
        else
          std::cout << rm.layer_speckle_std_db << " ("
                    << signed3(rm.layer_speckle_std_db - recording->speckle_std_db) << ") |";
      }
    }
    std::cout << "\n";
  }
  return 0;
}

const RegisterCommand reg([](CLI::App& root) {
  auto args = std::make_shared<TradeoffArgs>();
  auto* sub = root.add_subcommand("tradeoff", "Each fidelity level's speed and its error against L3, as a table");
  sub->add_option("--scene", args->scene_path, "Scene file (default: the embedded scene)")->check(CLI::ExistingFile);
  sub->add_option("--pings", args->pings, "Pings per level (L3: a fifth, at least 20)")->check(CLI::Range(2, 1000000))->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the ship's generator")->capture_default_str();
  sub->add_option("--recording", args->recording_path,
                  "The real EK60 recording's statistics (tests/data/echo/ek60_hac2015_38k_stats.json): adds each level's "
                  "error against it (the second reference)")
      ->check(CLI::ExistingFile);
  sub->callback([args] {
    const int rc = run_tradeoff(*args);
    if (rc != 0) throw ExitStatus{rc};
  });
});

}  // namespace

}  // namespace echotwin::cli
