// Bottom detection over L1/L2 pings: accuracy within IMO MSC.74(69) (±0.5 m on the 20 m scale,
// ±2.5 % of depth otherwise) over flat, sloped and rolling (±10 deg) seabeds at both frequencies;
// the device's sound-speed setting shows as the depth error it causes; tracking and lost bottom.

#include <gtest/gtest.h>

#include <cmath>

#include "core/detection/bottom_detector.hpp"
#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {

double imo_tolerance_m(double depth_m, double range_scale_m) {
  if (range_scale_m <= 20.0) return 0.5;
  return std::max(0.025 * depth_m, range_scale_m <= 200.0 ? 0.5 : 0.0);
}

double scale_for(double depth_m) {
  for (double s : {20.0, 50.0, 100.0, 200.0, 500.0, 1000.0}) if (depth_m * 1.2 < s) return s;
  return 2000.0;
}

/// Geometric truth: vertical depth H, seabed slope beta, combined tilt of the beam. The shortest
/// slant range to the plane is H cos(beta); a sounder's reading is the shortest range inside its
/// beam, which is what the tolerance is checked against.
struct Scenario {
  const char* name;
  Fidelity level;
  double f_hz, beam_deg, tau_s, depth_m, slope_deg, roll_amp_deg;
};

}  // namespace

class DetectionAccuracy : public ::testing::TestWithParam<Scenario> {};

TEST_P(DetectionAccuracy, WithinImoAccuracy) {
  const Scenario& sc = GetParam();
  EchoConfig cfg;
  cfg.fidelity = sc.level;
  if (sc.level == Fidelity::l2) cfg.phenomena.speckle = SpeckleConfig{};
  const auto engine = EchoEngine::create(cfg);
  BottomDetector det;
  ShipRng rng(7);
  const double scale = scale_for(sc.depth_m);
  int detected = 0, total = 0;
  for (int i = 0; i < 60; ++i) {
    PingInput in = flat_input(sc.depth_m, 2.5);
    in.ping_number = static_cast<std::uint64_t>(i);
    in.t_s = i * 0.5;
    in.slope_deg = sc.slope_deg;
    in.slope_azimuth_deg = 30.0;
    in.roll_deg = sc.roll_amp_deg * std::sin(2 * M_PI * in.t_s / 8.0);  // ±amp, 8 s period
    in.pitch_deg = 0.5 * sc.roll_amp_deg * std::cos(2 * M_PI * in.t_s / 6.0);
    in.water.true_sound_speed_mps = 1500.0;
    const auto ch = channel(sc.f_hz, sc.beam_deg, sc.tau_s, 0.0, scale, 1000);
    const Ping p = engine.ping(in, ch, rng);
    const Detection d = det.update(p);
    ++total;
    if (!d.depth_below_transducer_m) continue;
    ++detected;
    ASSERT_TRUE(p.true_depth_below_transducer_m);
    const double truth = *p.true_depth_below_transducer_m;
    EXPECT_NEAR(*d.depth_below_transducer_m, truth, imo_tolerance_m(truth, scale)) << sc.name << " ping " << i;
    EXPECT_GT(d.confidence, 0.0);
  }
  EXPECT_GE(detected, total - 2) << sc.name;
}

const Scenario scenarios[] = {
    {"L1_50k_flat_15m", Fidelity::l1, 50e3, 30, 0.3e-3, 15, 0, 0},
    {"L1_200k_flat_15m", Fidelity::l1, 200e3, 10, 0.1e-3, 15, 0, 0},
    {"L1_50k_flat_120m", Fidelity::l1, 50e3, 30, 1e-3, 120, 0, 0},
    {"L1_200k_flat_120m", Fidelity::l1, 200e3, 10, 0.5e-3, 120, 0, 0},
    {"L1_50k_slope8_60m", Fidelity::l1, 50e3, 30, 0.6e-3, 60, 8, 0},
    {"L1_200k_slope8_60m", Fidelity::l1, 200e3, 10, 0.6e-3, 60, 8, 0},
    {"L1_50k_roll10_40m", Fidelity::l1, 50e3, 30, 0.6e-3, 40, 0, 10},
    {"L1_200k_roll10_40m", Fidelity::l1, 200e3, 10, 0.3e-3, 40, 0, 10},
    {"L2_50k_roll10_slope5_80m", Fidelity::l2, 50e3, 30, 1e-3, 80, 5, 10},
    {"L2_200k_roll10_slope5_18m", Fidelity::l2, 200e3, 10, 0.1e-3, 18, 5, 10},
    {"L2_200k_flat_400m", Fidelity::l2, 200e3, 10, 1e-3, 400, 0, 0},
};

INSTANTIATE_TEST_SUITE_P(Imo, DetectionAccuracy, ::testing::ValuesIn(scenarios),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Detection, SoundSpeedSettingGivesTheRealError) {
  // True water 1530 m/s, device set to 1500 m/s: the depth reads 1500/1530 of the truth (-2 %).
  EchoConfig cfg;
  cfg.water.sound_speed_mps = 1530.0;
  cfg.seabed_relief_scale = 0.0;  // a plane: the relief's earlier onset (13 cm rms here) is another test's
  const auto engine = EchoEngine::create(cfg);
  PingInput in = flat_input(100.0);
  in.water.true_sound_speed_mps = 1530.0;
  auto ch = channel(50e3, 30, 0.6e-3, 0.0, 200.0, 4000);
  ShipRng rng(1);
  const Detection wrong = BottomDetector::detect_once(engine.ping(in, ch, rng));
  ch.sound_speed_setting_mps = 1530.0;
  const Detection right = BottomDetector::detect_once(engine.ping(in, ch, rng));
  ASSERT_TRUE(wrong.depth_below_transducer_m && right.depth_below_transducer_m);
  EXPECT_NEAR(*right.depth_below_transducer_m, 100.0, 0.1);
  EXPECT_NEAR(*wrong.depth_below_transducer_m, 100.0 * 1500.0 / 1530.0, 0.1);
}

TEST(Detection, GainChangesThePictureNotTheDepth) {
  const auto engine = EchoEngine::create(EchoConfig{});
  const PingInput in = flat_input(30.0);
  auto ch = channel(200e3, 10, 0.3e-3, 0.0, 50.0, 1000);
  ShipRng rng(1);
  ch.gain = 0;
  const Detection lo = BottomDetector::detect_once(engine.ping(in, ch, rng));
  ch.gain = 9;
  const Ping hi_ping = engine.ping(in, ch, rng);
  const Detection hi = BottomDetector::detect_once(hi_ping);
  ASSERT_TRUE(lo.depth_below_transducer_m && hi.depth_below_transducer_m);
  EXPECT_NEAR(*lo.depth_below_transducer_m, *hi.depth_below_transducer_m, 1e-4);  // float samples
  EXPECT_NEAR(hi_ping.gain_db, 4 * 3.0, 1e-12);
}

TEST(Detection, LostBottomAfterNPingsAndReacquire) {
  const auto engine = EchoEngine::create(EchoConfig{});
  DetectorSettings s;
  s.lost_after_pings = 3;
  BottomDetector det(s);
  ShipRng rng(3);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000);
  PingInput in = flat_input(40.0);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(det.update(engine.ping(in, ch, rng)).depth_below_transducer_m);
  // No chart under the ship: noise only.
  in.seabed_depth_below_surface_m.reset();
  Detection d;
  for (int i = 0; i < 2; ++i) {
    d = det.update(engine.ping(in, ch, rng));
    EXPECT_FALSE(d.depth_below_transducer_m);
    EXPECT_TRUE(d.tracking);
    EXPECT_EQ(d.pings_without_bottom, i + 1);
  }
  d = det.update(engine.ping(in, ch, rng));
  EXPECT_FALSE(d.tracking);
  // A new bottom outside the old gate is found once the track is dropped.
  // (The ping it first appears in has no reference for interference rejection: the next one.)
  in.seabed_depth_below_surface_m = 75.0;
  det.update(engine.ping(in, ch, rng));
  d = det.update(engine.ping(in, ch, rng));
  ASSERT_TRUE(d.depth_below_transducer_m);
  EXPECT_NEAR(*d.depth_below_transducer_m, 75.0, 0.5);
}

TEST(Detection, TrackingGateIgnoresAStrongerEchoOutsideIt) {
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l2;
  InterferenceConfig ic;
  ic.interval_s = 1000.0;  // one pulse, placed at 60 m in the second ping
  ic.level_db = 40.0;
  ic.phase_s = 1.0 + 2.0 * 60.0 / 1500.0;
  cfg.phenomena.interference = ic;
  const auto engine = EchoEngine::create(cfg);
  BottomDetector det;
  ShipRng rng(3);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000);
  PingInput in = flat_input(30.0);
  in.t_s = 0.0;
  ASSERT_TRUE(det.update(engine.ping(in, ch, rng)).depth_below_transducer_m);
  in.t_s = 1.0;
  const Ping p = engine.ping(in, ch, rng);
  // The untracked pick goes to the interference pulse; the tracker stays on the bottom.
  const Detection once = BottomDetector::detect_once(p);
  ASSERT_TRUE(once.depth_below_transducer_m);
  EXPECT_NEAR(*once.depth_below_transducer_m, 60.0, 0.5);
  const Detection tracked = det.update(p);
  ASSERT_TRUE(tracked.depth_below_transducer_m);
  EXPECT_NEAR(*tracked.depth_below_transducer_m, 30.0, 0.3);
}

TEST(Detection, AJumpOutsideTheGateIsFollowedAfterTwoPings) {
  // A repositioned ship (or a cliff): 40 m -> 70 m, far outside the 6 m gate. The first ping
  // finds it only in the wide search and waits; the second confirms it.
  const auto engine = EchoEngine::create(EchoConfig{});
  BottomDetector det;
  ShipRng rng(3);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(det.update(engine.ping(flat_input(40.0), ch, rng)).depth_below_transducer_m);
  Detection d = det.update(engine.ping(flat_input(70.0), ch, rng));
  EXPECT_FALSE(d.depth_below_transducer_m);
  EXPECT_TRUE(d.tracking);
  // The second ping is the first in which interference rejection keeps it; the third confirms it.
  d = det.update(engine.ping(flat_input(70.0), ch, rng));
  EXPECT_FALSE(d.depth_below_transducer_m && std::fabs(*d.depth_below_transducer_m - 70.0) > 6.0);
  d = det.update(engine.ping(flat_input(70.0), ch, rng));
  ASSERT_TRUE(d.depth_below_transducer_m);
  EXPECT_NEAR(*d.depth_below_transducer_m, 70.0, imo_tolerance_m(70.0, 100.0));
  EXPECT_GT(d.confidence, 0.0);
  // The track is at 70 m now: the next ping is found in its gate at once.
  d = det.update(engine.ping(flat_input(70.0), ch, rng));
  ASSERT_TRUE(d.depth_below_transducer_m);
  EXPECT_NEAR(*d.depth_below_transducer_m, 70.0, imo_tolerance_m(70.0, 100.0));
}

TEST(Detection, OnePingsStrayEchoDuringADropOutDoesNotMoveTheTrack) {
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l2;
  InterferenceConfig ic;
  ic.interval_s = 1000.0;  // one pulse, at 60 m in the ping at t = 1 s
  ic.level_db = 40.0;
  ic.phase_s = 1.0 + 2.0 * 60.0 / 1500.0;
  cfg.phenomena.interference = ic;
  const auto engine = EchoEngine::create(cfg);
  BottomDetector det;
  ShipRng rng(3);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000);
  PingInput in = flat_input(30.0);
  in.t_s = 0.0;
  ASSERT_TRUE(det.update(engine.ping(in, ch, rng)).depth_below_transducer_m);
  // The bottom echo is lost for one ping (no seabed drawn) while the spike is there.
  in.t_s = 1.0;
  in.seabed_depth_below_surface_m.reset();
  const Ping spike = engine.ping(in, ch, rng);
  ASSERT_TRUE(BottomDetector::detect_once(spike).depth_below_transducer_m);  // the spike is detectable
  EXPECT_FALSE(det.update(spike).depth_below_transducer_m);
  in.t_s = 2.0;
  in.seabed_depth_below_surface_m = 30.0;
  const Detection d = det.update(engine.ping(in, ch, rng));
  ASSERT_TRUE(d.depth_below_transducer_m);
  EXPECT_NEAR(*d.depth_below_transducer_m, 30.0, 0.3);
}

TEST(Detection, AJumpToShallowerWaterDoesNotStayOnTheMultipleInTheOldGate) {
  // 40 m -> 18.5 m (a repositioned ship): the new bottom's second echo, at 2 x 18.5 + draft, lies
  // inside the old 40 m gate. The first echo outside the gate is stronger than that multiple, so
  // after two agreeing pings it is the bottom; it must not stay on the multiple.
  const auto engine = EchoEngine::create(EchoConfig{});
  BottomDetector det;
  ShipRng rng(3);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000);
  const double draft = 2.5;
  for (int i = 0; i < 3; ++i)
    ASSERT_TRUE(det.update(engine.ping(flat_input(40.0, draft), ch, rng)).depth_below_transducer_m);
  const Ping shallow = engine.ping(flat_input(18.5, draft), ch, rng);
  // The old gate really holds the multiple (else this test shows nothing).
  const Detection in_old_gate = BottomDetector::detect_in(shallow, DetectorSettings{}, 34.0, 46.0);
  ASSERT_TRUE(in_old_gate.depth_below_transducer_m);
  EXPECT_NEAR(*in_old_gate.depth_below_transducer_m, 2 * 18.5 + draft, 1.0);
  det.update(shallow);
  Detection d;
  for (int i = 0; i < 3; ++i) d = det.update(engine.ping(flat_input(18.5, draft), ch, rng));
  ASSERT_TRUE(d.depth_below_transducer_m);
  EXPECT_NEAR(*d.depth_below_transducer_m, 18.5, imo_tolerance_m(18.5, 100.0));
}

// Noise after TVG rises by 20 log R + 2 alpha R: on a deep scale over out-of-reach water every late
// sample is loud. The noise-relative criterion takes none of it for the bottom (issue 15: 200 kHz
// on 800 m over 3000 m used to report 472-556 m), with the track kept across the pings.
TEST(Detection, OutOfReachNoiseGivesNoDepth) {
  for (Fidelity level : {Fidelity::l1, Fidelity::l2}) {
    EchoConfig cfg;
    cfg.fidelity = level;
    if (level == Fidelity::l2) cfg.phenomena.speckle = SpeckleConfig{};
    const auto engine = EchoEngine::create(cfg);
    for (double f : {50e3, 200e3}) {
      for (double scale : {20.0, 200.0, 800.0, 2000.0}) {
        BottomDetector det;
        ShipRng rng(11);
        for (int i = 0; i < 20; ++i) {
          PingInput in = flat_input(3000.0, 2.5);
          in.t_s = i;
          const Detection d = det.update(engine.ping(in, channel(f, f < 1e5 ? 30 : 10, 2e-3, 0.0, scale, 1000), rng));
          EXPECT_FALSE(d.depth_below_transducer_m) << fidelity_name(level) << " " << f << " Hz on " << scale << " m: "
                                                   << d.depth_below_transducer_m.value_or(0);
        }
      }
    }
  }
}

// The noise estimate follows the ping's own noise (L1: the mean, TVG'd) within the extrapolation's
// error: its window lies a guard before each sample, and the extrapolation along its rise leaves
// the curvature of 20 log R + 2 alpha R over about two windows (< 1 dB past the first third of
// the range). Where the TVG stops at its range (200 kHz reaches 120 dB near 700 m) the
// extrapolated rise overshoots the held noise: it may overstate the noise, never understate it.
TEST(Detection, NoiseProfileFollowsTheTvgNoise) {
  const auto engine = EchoEngine::create(EchoConfig{});
  PingInput in = flat_input(3000.0, 2.5);
  ShipRng rng(1);
  const Ping p50 = engine.ping(in, channel(50e3, 30, 1e-3, 0.0, 800.0, 1000), rng);
  const auto n50 = noise_profile(p50);
  ASSERT_EQ(n50.size(), p50.samples_db.size());
  for (std::size_t k = 320; k < n50.size(); ++k) EXPECT_NEAR(n50[k], p50.samples_db[k], 1.0) << k;
  const Ping p200 = engine.ping(in, channel(200e3, 10, 1e-3, 0.0, 800.0, 1000), rng);
  const auto n200 = noise_profile(p200);
  for (std::size_t k = 320; k < n200.size(); ++k) EXPECT_GE(n200[k], p200.samples_db[k] - 1.0) << k;
}

// Confidence comes from the peak's SNR: the same bottom under 60 dB more self-noise (self-noise
// dominates the 50 kHz noise, acoustics.md §1.10) is still found, 60 dB less clear, less confident.
TEST(Detection, ConfidenceFallsWithTheSignalToNoiseRatio) {
  EchoConfig quiet, noisy;
  noisy.noise.self_noise_db = quiet.noise.self_noise_db + 60.0;
  const PingInput in = flat_input(150.0, 2.5);
  const auto ch = channel(50e3, 30, 1e-3, 0.0, 200.0, 1000);
  ShipRng rng(1);
  const Detection a = BottomDetector::detect_once(EchoEngine::create(quiet).ping(in, ch, rng));
  const Detection b = BottomDetector::detect_once(EchoEngine::create(noisy).ping(in, ch, rng));
  ASSERT_TRUE(a.depth_below_transducer_m && b.depth_below_transducer_m);
  EXPECT_NEAR(a.snr_db - b.snr_db, 60.0, 3.0);
  EXPECT_GT(a.confidence, b.confidence);
  EXPECT_NEAR(*b.depth_below_transducer_m, 150.0, 150.0 * 0.025);
}

// The threshold is on the displayed level, gain included: too little gain loses a weak bottom
// that the default gain finds (the picture and the depth both change, as on a real sounder).
TEST(Detection, TooLittleGainLosesAWeakBottom) {
  EchoConfig clay;
  clay.default_sediment = "clay";  // a weak bottom: about -24 dB at 350 m, 50 kHz
  const auto engine = EchoEngine::create(clay);
  const PingInput in = flat_input(350.0, 2.5);
  auto ch = channel(50e3, 30, 1.5e-3, 0.0, 500.0, 1000);
  ShipRng rng(1);
  const Detection at5 = BottomDetector::detect_once(engine.ping(in, ch, rng));
  ASSERT_TRUE(at5.depth_below_transducer_m);
  ch.gain = 0;
  const Ping p0 = engine.ping(in, ch, rng);
  const Detection at0 = BottomDetector::detect_once(p0);
  EXPECT_FALSE(at0.depth_below_transducer_m) << "peak " << at5.peak_db << " dB";
  EXPECT_LT(at5.peak_db + p0.gain_db, DetectorSettings{}.min_peak_db);
}
