// The engine's stage list, L2 phenomena, L3 against L1, determinism, and stability sweeps.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/acoustics/acoustics.hpp"
#include "core/detection/bottom_detector.hpp"
#include "core/scene/json_reader.hpp"
#include "core/scene/scene.hpp"
#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {

bool has_stage(const EchoEngine& e, EchoStage s) {
  return std::find(e.stages().begin(), e.stages().end(), s) != e.stages().end();
}

double mean_db(const Ping& p, double r0, double r1) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < p.samples_db.size(); ++k) {
    const double r = p.range_start_m + k * p.range_step_m;
    if (r >= r0 && r < r1) sum += std::pow(10.0, p.samples_db[k] / 10.0), ++n;
  }
  return 10 * std::log10(sum / std::max(n, 1));
}

}  // namespace

TEST(EchoEngine, BuildsExactlyTheNamedStages) {
  EchoConfig c;
  c.fidelity = Fidelity::l1;
  c.phenomena.speckle = SpeckleConfig{};  // an L2 phenomenon: not run at L1
  auto e = EchoEngine::create(c);
  EXPECT_TRUE(has_stage(e, EchoStage::bottom));
  EXPECT_TRUE(has_stage(e, EchoStage::multiples));
  EXPECT_FALSE(has_stage(e, EchoStage::speckle));
  c.fidelity = Fidelity::l2;
  e = EchoEngine::create(c);
  EXPECT_TRUE(has_stage(e, EchoStage::speckle));
  EXPECT_FALSE(has_stage(e, EchoStage::fish));
  EXPECT_FALSE(has_stage(e, EchoStage::layers));
  EXPECT_FALSE(has_stage(e, EchoStage::interference));
  c.multiples.count = 1;
  c.phenomena.fish = FishConfig{};
  c.phenomena.layers = {VolumeLayer{}};
  e = EchoEngine::create(c);
  EXPECT_FALSE(has_stage(e, EchoStage::multiples));
  EXPECT_TRUE(has_stage(e, EchoStage::fish));
  EXPECT_TRUE(has_stage(e, EchoStage::layers));
  c.fidelity = Fidelity::l3;
  e = EchoEngine::create(c);
  EXPECT_TRUE(has_stage(e, EchoStage::coherent_bottom));
  EXPECT_FALSE(has_stage(e, EchoStage::bottom));
  c.default_sediment = "no-such-mud";
  EXPECT_THROW(EchoEngine::create(c), std::invalid_argument);
}

TEST(EchoEngine, L1IsDeterministicAndL2RepeatsForTheSameSeed) {
  EchoConfig c;
  c.fidelity = Fidelity::l2;
  c.phenomena.speckle = SpeckleConfig{};
  c.phenomena.fish = FishConfig{};
  c.phenomena.fish->density_per_m3 = 1e-3;
  const auto e = EchoEngine::create(c);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000);
  ShipRng a(42), b(42), other(43);
  const PingInput in = flat_input(60.0);
  EXPECT_EQ(e.ping(in, ch, a), e.ping(in, ch, b));
  EXPECT_NE(e.ping(in, ch, a).samples_db, e.ping(in, ch, other).samples_db);
}

TEST(EchoEngine, MultiplesAtTheImageRanges) {
  // acoustics.md §1.8: R_n = n R1 + (n - 1) z_t; on a TVG'd display the second echo is about
  // 20 log |R_b| + 20 log |R_s| below the first (plus absorption and the 1.8 dB spreading rest).
  EchoConfig c;
  c.multiples.count = 3;
  c.multiples.surface_reflection = 1.0;
  c.default_sediment = "rock";
  // A plane: the image geometry is what is checked here; the seabed relief's spread of the onset
  // (8-12 cm rms for rock under this beam) is EchoCalibration.SeabedReliefSpreadsTheOnset's.
  c.seabed_relief_scale = 0.0;
  const auto e = EchoEngine::create(c);
  const double r1 = 20.0, zt = 3.0;
  const auto ch = channel(50e3, 30, 0.3e-3, 0.0, 80.0, 4000);
  ShipRng rng(1);
  const Ping p = e.ping(flat_input(r1, zt), ch, rng);
  const Envelope first = measure(p, 0, 1500);
  const std::size_t k2 = static_cast<std::size_t>((2 * r1 + zt - 2.0 - p.range_start_m) / p.range_step_m);
  const Envelope second = measure(p, k2, k2 + 400);
  const std::size_t k3 = static_cast<std::size_t>((3 * r1 + 2 * zt - 2.0 - p.range_start_m) / p.range_step_m);
  const Envelope third = measure(p, k3, k3 + 400);
  EXPECT_NEAR(first.leading_edge_m, r1, 0.02);
  EXPECT_NEAR(second.leading_edge_m, 2 * r1 + zt, 0.05);
  EXPECT_NEAR(third.leading_edge_m, 3 * r1 + 2 * zt, 0.05);
  const double drop = first.peak_db - second.peak_db;
  EXPECT_GT(drop, 1.0);
  EXPECT_LT(drop, 12.0);  // rock: |R_b| ~ 0.7 -> ~3 dB + geometry
  EXPECT_GT(second.peak_db - third.peak_db, 1.0);
}

TEST(EchoEngine, AbsorptionLosesThe200kHzBottomInDeepWater) {
  EchoConfig c;
  const auto e = EchoEngine::create(c);
  ShipRng rng(1);
  const PingInput in = flat_input(800.0);
  const Ping lo = e.ping(in, channel(50e3, 30, 2e-3, 0.0, 1000.0, 1000), rng);
  const Ping hi = e.ping(in, channel(200e3, 10, 2e-3, 0.0, 1000.0, 1000), rng);
  EXPECT_TRUE(BottomDetector::detect_once(lo).depth_below_transducer_m);
  // The bottom's margin over the TVG'd noise just above it: wide at 50 kHz, gone at 200 kHz
  // (2 alpha R = 87 dB at 800 m, acoustics.md §0).
  const double lo_margin = measure(lo, 780, 830).peak_db - mean_db(lo, 700, 790);
  const double hi_margin = measure(hi, 780, 830).peak_db - mean_db(hi, 700, 790);
  EXPECT_GT(lo_margin, 30.0);
  EXPECT_LT(hi_margin, 15.0);
  EXPECT_GT(mean_db(hi, 600, 790), mean_db(lo, 600, 790) + 20.0);  // noise fog at 200 kHz
}

TEST(EchoEngine, LayersFishBubblesInterferenceAndWrecksShow) {
  EchoConfig c;
  c.fidelity = Fidelity::l2;
  VolumeLayer layer;
  layer.depth_m = 20.0;
  layer.thickness_m = 6.0;
  layer.sv_db = -55.0;
  c.phenomena.layers = {layer};
  FishSchool school;
  school.centre = {43.0, 5.0};
  school.depth_m = 35.0;
  school.count = 300;
  school.ts_db = -35.0;
  c.phenomena.fish = FishConfig{};
  c.phenomena.fish->schools = {school};
  c.phenomena.bubbles = BubblesConfig{};
  c.phenomena.bubbles->dropout_probability = 1.0;
  c.phenomena.bubbles->dropout_mean_pings = 1.0;
  c.phenomena.point_targets = PointTargetsConfig{};
  EchoSetup setup;
  setup.point_targets = {PointTarget{{43.0, 5.00002}, 42.0, "WRECKS"}};
  c.water.wind_speed_mps = 15.0;
  const auto e = EchoEngine::create(c, setup);
  const auto ch = channel(50e3, 30, 0.6e-3, 0.0, 60.0, 1200);
  ShipRng rng(5);
  PingInput in = flat_input(49.0, 1.0);
  const Ping p = e.ping(in, ch, rng);
  // Layer at its Sv (between 18 and 22 m below the surface, i.e. 17-21 m range).
  EXPECT_NEAR(mean_db(p, 17.5, 20.5), -55.0, 0.5);
  // School and wreck stand above the layer-free water around them.
  EXPECT_GT(mean_db(p, 32.0, 37.0), mean_db(p, 25.0, 28.0) + 10.0);
  EXPECT_GT(mean_db(p, 40.5, 42.5), mean_db(p, 25.0, 28.0) + 10.0);
  // Bubbles: a band just below the transducer that grows with wind.
  EXPECT_GT(mean_db(p, 0.5, 1.5), mean_db(p, 25.0, 28.0) + 10.0);
  // Drop-outs at speed: the bottom falls by tens of dB in those pings.
  in.speed_mps = 10.0;
  const Ping fast = e.ping(in, ch, rng);
  EXPECT_LT(mean_db(fast, 48.0, 49.0), mean_db(p, 48.0, 49.0) - 5.0);
  // Interference: a one-way pulse at (c/2)(T_other - t_ping).
  EchoConfig ci;
  ci.fidelity = Fidelity::l2;
  InterferenceConfig ic;
  ic.interval_s = 0.51;
  ic.level_db = 30.0;
  ci.phenomena.interference = ic;
  const auto ei = EchoEngine::create(ci);
  std::vector<double> where;
  for (int i = 1; i <= 5; ++i) {
    PingInput pi = flat_input(200.0);
    pi.t_s = 0.5 * i;
    const Ping q = ei.ping(pi, channel(50e3, 30, 0.6e-3, 0.0, 100.0, 1000), rng);
    for (std::size_t k = 0; k < q.samples_db.size(); ++k)
      if (q.samples_db[k] > 15.0) {  // the 30 dB pulse, clipped at the receiver's +20 dB ceiling
        where.push_back(q.range_start_m + k * q.range_step_m);
        break;
      }
  }
  ASSERT_EQ(where.size(), 5u);
  for (std::size_t i = 1; i < where.size(); ++i) EXPECT_NEAR(where[i] - where[i - 1], 750.0 * 0.01, 0.15);  // the drifting line
}

TEST(EchoEngine, L3MeanMatchesL1) {
  // The coherent point-scatter sum averages to the L1 kernel (incoherent mean): mean envelope over
  // the bottom echo within 1 dB RMS after 200 pings at 200 places. L3's scatterers are fixed on the
  // seabed (core_echo_l3_test.cpp), so the pings average only if the ship moves: 20 m (three 6.3 m
  // footprints) north per ping over the same depth.
  EchoConfig c;
  c.multiples.count = 1;
  auto l1 = EchoEngine::create(c);
  c.fidelity = Fidelity::l3;
  c.coherent.scatterers_per_ping = 5000;
  auto l3 = EchoEngine::create(c);
  const auto ch = channel(50e3, 12, 0.3e-3, 25.0, 10.0, 400);
  PingInput in = flat_input(30.0);
  in.roll_deg = 4.0;
  ShipRng rng(9);
  const Ping ref = l1.ping(in, ch, rng);
  const auto m = mean_over_places_vs(ref, l3, in, ch, rng, 200);
  EXPECT_GT(m.samples, 10);
  EXPECT_LT(m.rms_db, 1.0);
}

TEST(EchoEngine, SceneKeysAreStrict) {
  const std::string ok = R"({"schema": "echotwin.scene/1", "fidelity": "L2",
    "water": {"temperature_c": 12, "salinity_psu": 34, "wind_speed_mps": 8},
    "phenomena": {"speckle": {"k_distributed": true, "k_shape": 6},
                  "layers": [{"depth_m": 15, "thickness_m": 6, "sv_db": -55}],
                  "interference": {"interval_s": 0.7, "level_db": 25}}})";
  const Scene s = parse_scene(ok, "t.json", ".");
  EXPECT_EQ(s.echo.fidelity, Fidelity::l2);
  EXPECT_EQ(s.echo.water.temperature_c, 12.0);
  ASSERT_TRUE(s.echo.phenomena.speckle);
  EXPECT_TRUE(s.echo.phenomena.speckle->k_distributed);
  ASSERT_EQ(s.echo.phenomena.layers.size(), 1u);
  EXPECT_FALSE(s.echo.phenomena.fish);
  EXPECT_NEAR(s.echo.true_sound_speed_mps(), mackenzie_sound_speed_mps(12, 34, 10), 0.0);
  auto err = [](const std::string& j) {
    try {
      parse_scene(j, "t.json", ".");
    } catch (const SceneError& e) {
      return e.pointer() + " " + e.reason();
    }
    return std::string("no error");
  };
  EXPECT_EQ(err(R"({"schema": "echotwin.scene/1", "fidelity": "L7"})").rfind("/fidelity", 0), 0u);
  EXPECT_EQ(err(R"({"schema": "echotwin.scene/1", "phenomena": {"speckel": {}}})"), "/phenomena/speckel unknown key");
  EXPECT_EQ(err(R"({"schema": "echotwin.scene/1", "phenomena": {"layers": [{"depth_m": 5, "sv": -60}]}})"),
            "/phenomena/layers/0/sv unknown key");
  EXPECT_EQ(err(R"({"schema": "echotwin.scene/1", "water": {"temperature_c": 99}})").rfind("/water/temperature_c", 0), 0u);
  EXPECT_EQ(err(R"({"schema": "echotwin.scene/1", "phenomena": {"default_sediment": "cheese"}})").rfind("/phenomena/default_sediment", 0), 0u);
}

// Stability sweeps: depth 0.5 m to 6000 m, roll ±45 deg, every range scale and gain, both
// frequencies, zero and huge speed, absurd inputs: no NaN, no crash, samples of the asked size.
TEST(EchoStability, SweepsStayFinite) {
  EchoConfig c;
  c.fidelity = Fidelity::l2;
  c.phenomena.speckle = SpeckleConfig{true, 0.5};
  c.phenomena.layers = {VolumeLayer{}};
  c.phenomena.fish = FishConfig{};
  c.phenomena.fish->density_per_m3 = 1e-3;
  c.phenomena.bubbles = BubblesConfig{};
  c.phenomena.interference = InterferenceConfig{};
  const auto l2 = EchoEngine::create(c);
  c.fidelity = Fidelity::l1;
  const auto l1 = EchoEngine::create(c);
  c.fidelity = Fidelity::l3;
  c.coherent.scatterers_per_ping = 200;
  const auto l3 = EchoEngine::create(c);
  ShipRng rng(11);
  long pings = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const EchoEngine* e : {&l1, &l2, &l3})
    for (double depth : {0.5, 2.0, 20.0, 200.0, 1500.0, 6000.0})
      for (double roll : {-45.0, -10.0, 0.0, 25.0, 45.0})
        for (double f : {50e3, 200e3})
          for (double range : {5.0, 20.0, 50.0, 200.0, 800.0, 6500.0})
            for (int gain : {0, 5, 9})
              for (double speed : {0.0, 50.0}) {
                if (e == &l3 && (depth > 200.0 || range > 200.0)) continue;  // L3 is slow by design
                PingInput in = flat_input(depth, 2.0);
                in.roll_deg = roll;
                in.pitch_deg = roll / 3;
                in.speed_mps = speed;
                in.slope_deg = std::fabs(roll) / 2;
                auto ch = channel(f, f < 1e5 ? 30 : 10, range < 100 ? 0.2e-3 : 1e-3, 0.0, range, 500);
                ch.gain = gain;
                const Ping p = e->ping(in, ch, rng);
                ASSERT_EQ(p.samples_db.size(), 500u);
                for (float v : p.samples_db) ASSERT_TRUE(std::isfinite(v)) << depth << " " << roll << " " << range;
                ++pings;
              }
  EXPECT_GT(pings, 1000);
  // Absurd inputs.
  for (const EchoEngine* e : {&l1, &l2, &l3}) {
    PingInput in = flat_input(30.0);
    for (double bad : {nan, inf, -inf, -1e9, 1e12}) {
      PingInput b = in;
      b.seabed_depth_below_surface_m = bad;
      b.roll_deg = bad;
      b.heading_deg = bad;
      b.transducer_depth_m = bad;
      b.speed_mps = bad;
      b.slope_deg = bad;
      b.water.true_sound_speed_mps = bad;
      b.water.temperature_c = bad;
      auto ch = channel(bad, bad, bad, bad, bad, 300);
      ch.sound_speed_setting_mps = bad;
      ch.source_level_db = bad;
      ch.gain = 1000;
      const Ping p = e->ping(b, ch, rng);
      for (float v : p.samples_db) ASSERT_TRUE(std::isfinite(v));
      for (double t : {0.0, 1e-9, 1e12}) {
        PingInput tb = in;
        tb.t_s = t;
        tb.sediment = "no-such-sediment";
        for (float v : e->ping(tb, channel(50e3, 30, 1e-3, 0, 50, 0), rng).samples_db) ASSERT_TRUE(std::isfinite(v));
      }
    }
    // No seabed: noise only, no truth.
    in.seabed_depth_below_surface_m.reset();
    const Ping p = e->ping(in, channel(50e3, 30, 1e-3, 0, 50, 200), rng);
    EXPECT_FALSE(p.true_depth_below_transducer_m);
    EXPECT_EQ(p.samples_db.size(), 200u);
  }
}


TEST(EchoEngine, BadEchoValuesNameFileKeyAndReason) {
  auto what = [](const std::string& j) {
    try {
      parse_scene(j, "bad.json", ".");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = R"({"schema": "echotwin.scene/1", )";
  // Every message starts with the file and the key's JSON pointer, then says why.
  auto check = [&](const std::string& body, const std::string& pointer, const std::string& reason_part) {
    const std::string m = what(head + body + "}");
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find(pointer + ":"), std::string::npos) << m;
    EXPECT_NE(m.find(reason_part), std::string::npos) << m;
  };
  check(R"("phenomena": {"seabed_relief_scale": -1})", "/phenomena/seabed_relief_scale", "-1");
  check(R"("phenomena": {"transducer_q": 500})", "/phenomena/transducer_q", "500");
  check(R"("phenomena": {"fish": {"min_depth_m": 50, "max_depth_m": 20}})", "/phenomena/fish/max_depth_m", "shallower");
  check(R"("phenomena": {"layers": [{"thickness_m": 3}]})", "/phenomena/layers/0/depth_m", "");
  check(R"("phenomena": {"multiples": {"count": 2.5}})", "/phenomena/multiples/count", "whole number");
  check(R"("phenomena": {"fish": {"schools": [{"centre": [95, 0]}]}})", "/phenomena/fish/schools/0/centre/0", "95");
  check(R"("water": {"sound_speed_mps": 900})", "/water/sound_speed_mps", "900");
  check(R"("phenomena": {"bubbles": {"dropout_probability": 2}})", "/phenomena/bubbles/dropout_probability", "2");
}
