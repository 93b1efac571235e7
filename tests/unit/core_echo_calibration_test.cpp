// Calibration against the real EK60 38 kHz recording (acoustics.md §4): a scene with that sounder
// (38 kHz, 12.5 deg, 0.512 ms, c 1522.1 m/s, flat 66 m) must give a -10 dB bottom-echo thickness
// inside the recording's inter-quartile range, a peak-below-leading-edge offset within 0.3 m of the
// recording's, and a speckle standard deviation in a diffuse layer within 1 dB of the recording's.
// The recording's numbers come from tests/data/echo/ek60_hac2015_38k_stats.json, derived by
// scripts/echo_calibration.py with the same definitions as below; when the recording itself is
// present next to the repository (../shared/data/echo), they are re-derived here and compared.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/detection/bottom_detector.hpp"
#include "core/echo/recording_reference.hpp"
#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {

nlohmann::json recording_stats() {
  std::ifstream in(std::string(ECHOTWIN_TEST_DATA) + "/echo/ek60_hac2015_38k_stats.json");
  EXPECT_TRUE(in.good());
  return nlohmann::json::parse(in);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

constexpr double c_ek60 = 1522.1;
constexpr double step_ek60 = c_ek60 * 0.128e-3 / 2.0;  // 4 samples per 0.512 ms pulse

EchoConfig ek60_config() {
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l2;
  cfg.water.sound_speed_mps = c_ek60;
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
  ch.sound_speed_setting_mps = c_ek60;
  ch.samples = 1000;
  ch.range_m = 1000 * step_ek60;
  return ch;
}

// The EK60's own bottom detector, which made the recording's pick: "Backstep Min. Level ... The
// default value is -50 dB" (Simrad ER60 operator manual 850-164692 Rev. B, "Bottom Detection"
// dialogue): the depth is where the echo, walking back from its peak, first falls 50 dB below it.
// A navigational sounder's default (core/detection, 20 dB) picks later on the rise; comparing
// that pick with the EK60's was most of the former 0.38 m vs 0.73 m gap (docs/model.md).
DetectorSettings ek60_detector() {
  DetectorSettings s;
  s.backstep_db = 50.0;
  return s;
}

struct Measured {
  std::vector<double> thickness, offset;
};

double roll_amp() { return 3.0; }

// The survey ship was underway (speed not recorded; assumed 10 kn, 0.5 s pings: 2.6 m per ping,
// a fifth of the 13 m footprint), so the speckle of successive pings is partly new
// (core/echo/stages/speckle.cpp: speckle belongs to the seabed under the footprint).
constexpr double underway_m_per_ping = 10.0 * 1852.0 / 3600.0 * 0.5;

Measured measure_bottom(const EchoEngine& engine, int pings) {
  Measured m;
  ShipRng rng(2015);
  BottomDetector det(ek60_detector());
  const auto ch = ek60_channel();
  for (int i = 0; i < pings; ++i) {
    PingInput in = flat_input(66.2, 5.0);
    in.water.true_sound_speed_mps = c_ek60;
    in.t_s = 0.5 * i;
    in.transducer.lat_deg += i * underway_m_per_ping / m_per_deg;
    in.heave_m = 0.16 * std::sin(0.9 * i);
    in.transducer_depth_m = 5.0 - in.heave_m;
    // A ship at sea: the recording shows heave (std 0.16 m, acoustics.md §1.7); roll and pitch of a
    // few degrees come with it (amplitudes here are assumed, not measured).
    in.roll_deg = roll_amp() * std::sin(0.37 * i);
    in.pitch_deg = 0.5 * roll_amp() * std::cos(0.53 * i);
    const Ping p = engine.ping(in, ch, rng);
    const Detection d = det.update(p);
    if (!d.depth_below_transducer_m) continue;
    const double pick = *d.depth_below_transducer_m;
    // Same definitions as scripts/echo_calibration.py.
    const auto& s = p.samples_db;
    auto idx = [&](double r) { return static_cast<std::size_t>(std::max(0.0, (r - p.range_start_m) / p.range_step_m)); };
    std::size_t kp = idx(pick - 1.0);
    for (std::size_t k = idx(pick - 1.0); k < std::min(s.size(), idx(pick + 3.0)); ++k)
      if (s[k] > s[kp]) kp = k;
    std::size_t a = kp, b = kp;
    while (a > 0 && s[a - 1] >= s[kp] - 10.0) --a;
    while (b + 1 < s.size() && s[b + 1] >= s[kp] - 10.0) ++b;
    m.thickness.push_back(static_cast<double>(b - a + 1) * p.range_step_m);
    m.offset.push_back(p.range_start_m + static_cast<double>(kp) * p.range_step_m - pick);
  }
  return m;
}

}  // namespace

TEST(EchoCalibration, Ek60BottomEchoThickness) {
  const auto rec = recording_stats();
  const auto engine = EchoEngine::create(ek60_config());
  const Measured m = measure_bottom(engine, 300);
  ASSERT_GT(m.thickness.size(), 290u);
  const double thick = median(m.thickness);
  std::cout << "model: -10 dB thickness median " << thick << " m, peak below leading edge " << median(m.offset) << " m\n";
  EXPECT_GE(thick, rec["thickness_10db_q25_m"].get<double>());
  EXPECT_LE(thick, rec["thickness_10db_q75_m"].get<double>());
  // The figures (IQR 0.54-0.97 m) are those of acoustics.md §1.6.
  EXPECT_GE(thick, 0.54);
  EXPECT_LE(thick, 0.97);
}

// The recording's peak lies 0.73 m below the EK60's pick. The model gets there from the pick's
// definition (the EK60's -50 dB backstep, above) and the seabed relief inside the footprint
// (Jackson roughness spectrum of the sediment, core/echo/stages/bottom_kernel.cpp relief_rms_m), which spreads
// the onset of the echo; numbers in docs/model.md "Echo engine calibration".
TEST(EchoCalibration, Ek60PeakBelowLeadingEdge) {
  const auto rec = recording_stats();
  const auto engine = EchoEngine::create(ek60_config());
  const Measured m = measure_bottom(engine, 300);
  ASSERT_GT(m.offset.size(), 290u);
  std::cout << "model: peak below the EK60-style pick " << median(m.offset) << " m (recording "
            << rec["peak_below_pick_median_m"].get<double>() << " m)\n";
  EXPECT_NEAR(median(m.offset), rec["peak_below_pick_median_m"].get<double>(), 0.3);
}

TEST(EchoCalibration, SeabedReliefSpreadsTheOnset) {
  // The same sounder and sediment as a plane (seabed_relief_scale 0) and with the relief of its
  // Jackson roughness spectrum (medium sand: ~5 cm rms over the 13 m footprint): the relief moves
  // the EK60-style pick up (earlier), so pick-to-peak grows; the mean level of the echo stays.
  EchoConfig plane_cfg = ek60_config();
  plane_cfg.phenomena.speckle.reset();
  plane_cfg.fidelity = Fidelity::l1;
  EchoConfig sand_cfg = plane_cfg;
  plane_cfg.seabed_relief_scale = 0.0;
  const auto plane = EchoEngine::create(plane_cfg);
  const auto sand = EchoEngine::create(sand_cfg);
  ShipRng rng(1);
  PingInput in = flat_input(61.2, 5.0);
  in.water.true_sound_speed_mps = c_ek60;
  auto ch = ek60_channel();
  ch.samples = 8000;  // fine samples: the onset's shape, not the sampling, is compared
  const Ping pp = plane.ping(in, ch, rng), ps = sand.ping(in, ch, rng);
  const Detection dp = BottomDetector::detect_once(pp, ek60_detector());
  const Detection ds = BottomDetector::detect_once(ps, ek60_detector());
  ASSERT_TRUE(dp.depth_below_transducer_m && ds.depth_below_transducer_m);
  // The plane's -50 dB onset sits at the geometric range (within the rise and receiver smoothing).
  EXPECT_NEAR(*dp.depth_below_transducer_m, 61.2, 0.1);
  // Relief: earlier by a few sigma, never later, and not by more than the relief could reach.
  EXPECT_LT(*ds.depth_below_transducer_m, *dp.depth_below_transducer_m - 0.05);
  EXPECT_GT(*ds.depth_below_transducer_m, *dp.depth_below_transducer_m - 0.4);
  // Energy: the sum of the echo's linear samples agrees within 0.5 dB.
  auto energy = [](const Ping& p) {
    double e = 0;
    for (float v : p.samples_db) e += std::pow(10.0, v / 10.0);
    return 10.0 * std::log10(e);
  };
  EXPECT_NEAR(energy(ps), energy(pp), 0.5);
}

TEST(EchoCalibration, SpeckleStdInADiffuseLayer) {
  const auto rec = recording_stats();
  EchoConfig cfg = ek60_config();
  VolumeLayer layer;
  layer.depth_m = 42.5;
  layer.thickness_m = 30.0;
  layer.sv_db = -68.0;  // acoustics.md §1.12: diffuse water 30-55 m at 38 kHz
  cfg.phenomena.layers = {layer};
  const auto engine = EchoEngine::create(cfg);
  const auto ch = ek60_channel();
  ShipRng rng(6);
  // Residuals about the mean profile over the pings, 30-55 m (scripts/echo_calibration.py).
  std::vector<std::vector<float>> pings;
  // Independent realisations of the layer's speckle: 20 m (1.5 footprints) between pings.
  for (int i = 0; i < 300; ++i) {
    PingInput in = flat_input(66.2, 5.0);
    in.water.true_sound_speed_mps = c_ek60;
    in.transducer.lat_deg += i * 20.0 / m_per_deg;
    pings.push_back(engine.ping(in, ch, rng).samples_db);
  }
  const Ping ref = engine.ping(flat_input(66.2, 5.0), ch, rng);
  double sum2 = 0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < ref.samples_db.size(); ++k) {
    const double r = ref.range_start_m + k * ref.range_step_m + 5.0;  // depth below the surface
    if (r < 30.0 || r >= 55.0) continue;
    double mean = 0;
    for (const auto& p : pings) mean += p[k];
    mean /= pings.size();
    for (const auto& p : pings) sum2 += (p[k] - mean) * (p[k] - mean), ++count;
  }
  const double std_db = std::sqrt(sum2 / count);
  std::cout << "model: speckle std " << std_db << " dB (Rayleigh theory 5.57 dB)\n";
  EXPECT_NEAR(std_db, rec["speckle_std_db"].get<double>(), 1.0);
  EXPECT_NEAR(std_db, 5.57, 0.15);  // exponential intensity: 10/ln10 * pi/sqrt(6)

  // K-distributed speckle has the heavier tail of the real layer.
  cfg.phenomena.speckle->k_distributed = true;
  cfg.phenomena.speckle->k_shape = 10.0;
  const auto k_engine = EchoEngine::create(cfg);
  pings.clear();
  for (int i = 0; i < 300; ++i) {
    PingInput in = flat_input(66.2, 5.0);
    in.water.true_sound_speed_mps = c_ek60;
    in.transducer.lat_deg += i * 20.0 / m_per_deg;
    pings.push_back(k_engine.ping(in, ch, rng).samples_db);
  }
  sum2 = 0;
  count = 0;
  for (std::size_t k = 0; k < ref.samples_db.size(); ++k) {
    const double r = ref.range_start_m + k * ref.range_step_m + 5.0;
    if (r < 30.0 || r >= 55.0) continue;
    double mean = 0;
    for (const auto& p : pings) mean += p[k];
    mean /= pings.size();
    for (const auto& p : pings) sum2 += (p[k] - mean) * (p[k] - mean), ++count;
  }
  const double k_std = std::sqrt(sum2 / count);
  std::cout << "model: K (nu = 10) speckle std " << k_std << " dB\n";
  EXPECT_GT(k_std, std_db + 0.1);
  EXPECT_NEAR(k_std, rec["speckle_std_db"].get<double>(), 1.0);
}

TEST(EchoCalibration, RecordingStatsAreReproducibleFromTheCsv) {
  // Re-derive two of the numbers from the recording when it is reachable (not in CI images).
  const std::string csv = std::string(ECHOTWIN_TEST_DATA) + "/../../../shared/data/echo/echogram_hac_2015/D20150510-T202500_38kHz_Sv.csv";
  std::ifstream in(csv);
  if (!in) GTEST_SKIP() << "recording not present at " << csv;
  const auto rec = recording_stats();
  std::string line;
  std::getline(in, line);
  std::vector<double> ranges;
  {
    std::stringstream ss(line);
    std::string cell;
    for (int i = 0; std::getline(ss, cell, ','); ++i)
      if (i >= 3) ranges.push_back(std::stod(cell));
  }
  const double step = (ranges.back() - ranges.front()) / (ranges.size() - 1);
  std::vector<double> thickness, offset;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> sv;
    double pick = 0;
    for (int i = 0; std::getline(ss, cell, ','); ++i) {
      if (i == 2) pick = std::stod(cell);
      if (i >= 3) sv.push_back(cell.empty() ? -999.0 : std::stod(cell));
    }
    std::size_t lo = 0, hi = 0;
    while (lo < ranges.size() && ranges[lo] < pick - 1.0) ++lo;
    while (hi < ranges.size() && ranges[hi] < pick + 3.0) ++hi;
    std::size_t kp = lo;
    for (std::size_t k = lo; k < hi && k < sv.size(); ++k)
      if (sv[k] > sv[kp]) kp = k;
    std::size_t a = kp, b = kp;
    while (a > 0 && sv[a - 1] >= sv[kp] - 10.0) --a;
    while (b + 1 < sv.size() && sv[b + 1] >= sv[kp] - 10.0) ++b;
    thickness.push_back((b - a + 1) * step);
    offset.push_back(ranges[kp] - pick);
  }
  EXPECT_NEAR(median(thickness), rec["thickness_10db_median_m"].get<double>(), 0.01);
  EXPECT_NEAR(median(offset), rec["peak_below_pick_median_m"].get<double>(), 0.01);
}

TEST(EchoCalibration, EachLevelAgainstTheRecording) {
  // The trade table's second reference (docs/performance.md; `echotwin tradeoff --recording`):
  // each level's bottom-echo shape and speckle against the real recording's, measured by the one
  // function the CLI calls (core/echo/recording_reference.hpp), with the definitions above. L1
  // draws the mean envelope (no speckle) and no layers (an L2 phenomenon); L2 and L3 must meet the
  // requirements the L2 tests above hold (thickness inside the recording's IQR, pick-to-peak within
  // 0.3 m, layer speckle within 1 dB).
  const auto rec = recording_stats();
  const RecordingStats loaded = load_recording_stats(std::string(ECHOTWIN_TEST_DATA) + "/echo/ek60_hac2015_38k_stats.json");
  EXPECT_EQ(loaded.speckle_std_db, rec["speckle_std_db"].get<double>());
  for (const Fidelity f : {Fidelity::l1, Fidelity::l2, Fidelity::l3}) {
    const RecordingMeasure m = measure_in_recording_scene(f, f == Fidelity::l3 ? 150 : 300, 200);
    std::cout << "level L" << static_cast<int>(f) << ": -10 dB thickness " << m.thickness_10db_median_m << " m (recording "
              << rec["thickness_10db_median_m"].get<double>() << "), peak below pick " << m.peak_below_pick_median_m
              << " m (recording " << rec["peak_below_pick_median_m"].get<double>() << "), layer speckle std "
              << m.layer_speckle_std_db << " dB (recording " << rec["speckle_std_db"].get<double>() << "), layer mean "
              << m.layer_mean_re_sv_db << " dB re its Sv\n";
    ASSERT_GT(m.picks, (f == Fidelity::l3 ? 150 : 300) * 9 / 10);
    if (f == Fidelity::l1) {
      EXPECT_TRUE(std::isnan(m.layer_speckle_std_db));
      continue;
    }
    EXPECT_GE(m.thickness_10db_median_m, rec["thickness_10db_q25_m"].get<double>());
    EXPECT_LE(m.thickness_10db_median_m, rec["thickness_10db_q75_m"].get<double>());
    EXPECT_NEAR(m.peak_below_pick_median_m, rec["peak_below_pick_median_m"].get<double>(), 0.3);
    EXPECT_NEAR(m.layer_speckle_std_db, rec["speckle_std_db"].get<double>(), 1.0);
    EXPECT_NEAR(m.layer_mean_re_sv_db, 0.0, 0.5);  // speckle keeps the layer's mean level
  }
}
