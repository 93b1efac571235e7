// L1 bottom-echo geometry against acoustics.md §1.6's numerical check (polar quadrature over the
// plane, Kirchhoff-Gaussian + Lambert backscatter, rect pulse): leading edge (-20 dB) within 2 cm,
// -10 dB extent within 10 %, peak within 10 cm; flat, sloped and rolled, at 50 and 200 kHz.

#include <gtest/gtest.h>

#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {

struct Case {
  const char* name;
  double f_hz, beam_deg, tau_s, depth_m, slope_deg, roll_deg;
  double le_m, peak_m, first10_m, last10_m;
};

// acoustics.md §1.6, "Numerical check [computed here]" table.
const Case cases[] = {
    {"50k_H20_flat", 50e3, 30, 1e-3, 20, 0, 0, 19.99, 20.72, 20.02, 21.26},
    {"50k_H50_flat", 50e3, 30, 1e-3, 50, 0, 0, 49.99, 50.72, 50.04, 52.10},
    {"50k_H100_flat", 50e3, 30, 1e-3, 100, 0, 0, 99.98, 100.73, 100.05, 103.48},
    {"50k_H100_slope10", 50e3, 30, 1e-3, 100, 10, 0, 98.48, 99.20, 98.52, 102.74},
    {"50k_H100_slope20", 50e3, 30, 1e-3, 100, 20, 0, 93.97, 94.84, 94.04, 100.93},
    {"50k_H100_roll10", 50e3, 30, 1e-3, 100, 0, 10, 99.98, 100.73, 100.05, 104.32},
    {"200k_H50_flat", 200e3, 10, 0.3e-3, 50, 0, 0, 50.00, 50.22, 50.01, 50.48},
    {"200k_H50_slope10", 200e3, 10, 0.3e-3, 50, 10, 0, 49.28, 49.90, 49.38, 50.97},
    {"200k_H100_roll10", 200e3, 10, 0.3e-3, 100, 0, 10, 100.06, 101.15, 100.20, 103.39},
};

}  // namespace

class Geometry : public ::testing::TestWithParam<Case> {};

TEST_P(Geometry, MatchesTheReferenceQuadrature) {
  const Case& c = GetParam();
  const auto engine = EchoEngine::create(reference_config());
  PingInput in = flat_input(c.depth_m);
  in.slope_deg = c.slope_deg;
  in.slope_azimuth_deg = 90.0;
  in.roll_deg = c.roll_deg;
  // 2.5 mm samples over a window around the echo.
  const auto ch = channel(c.f_hz, c.beam_deg, c.tau_s, c.le_m - 5.0, 15.0, 6000);
  ShipRng rng(1);
  const Ping p = engine.ping(in, ch, rng);
  const Envelope e = measure(p);
  EXPECT_NEAR(e.leading_edge_m, c.le_m, 0.02) << c.name;
  // The peak is not part of the requirement (it is flat-topped on slopes); a loose check.
  EXPECT_NEAR(e.peak_m, c.peak_m, 0.2) << c.name;
  const double ref = c.last10_m - c.first10_m;
  EXPECT_NEAR(e.extent10_m(), ref, 0.10 * ref) << c.name << " first " << e.minus10_first_m << " last " << e.minus10_last_m;
  // The truth the engine reports is the closest point of the plane inside the -3 dB beam
  // (acoustics.md §1.6-1.7): H cos(beta), or H cos(beta) / cos(tilt - half beam) past the edge.
  ASSERT_TRUE(p.true_depth_below_transducer_m);
  const double perp = c.depth_m * std::cos(c.slope_deg * M_PI / 180);
  const double tilt = std::max(c.roll_deg, c.slope_deg);
  const double expect = tilt <= c.beam_deg / 2 ? perp : perp / std::cos((tilt - c.beam_deg / 2) * M_PI / 180);
  EXPECT_NEAR(*p.true_depth_below_transducer_m, expect, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Acoustics16, Geometry, ::testing::ValuesIn(cases),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(EchoGeometry, SampleStepDoesNotMoveTheEnergy) {
  // Cell averaging: the bottom echo's integrated energy is the same at 0.0025 m and 0.2 m samples.
  const auto engine = EchoEngine::create(reference_config());
  const PingInput in = flat_input(50.0);
  ShipRng rng(1);
  auto energy = [&](std::size_t n) {
    const auto ch = channel(50e3, 30, 1e-3, 40.0, 20.0, n);
    const Ping p = engine.ping(in, ch, rng);
    double e = 0;
    for (float v : p.samples_db) e += std::pow(10.0, v / 10.0) * p.range_step_m;
    return e;
  };
  const double fine = energy(8000), coarse = energy(100);
  EXPECT_NEAR(10 * std::log10(coarse / fine), 0.0, 0.1);
}

TEST(EchoGeometry, WrongSoundSpeedSettingScalesTheRange) {
  // The echo travels at the true speed; the device turns time into range with its setting.
  auto cfg = reference_config();
  cfg.water.sound_speed_mps = 1530.0;
  const auto engine = EchoEngine::create(cfg);
  PingInput in = flat_input(50.0);
  in.water.true_sound_speed_mps = 1530.0;
  const auto ch = channel(200e3, 10, 0.3e-3, 40.0, 20.0, 8000);
  ShipRng rng(1);
  const Envelope e = measure(engine.ping(in, ch, rng));
  EXPECT_NEAR(e.leading_edge_m, 50.0 * 1500.0 / 1530.0, 0.02);
}
