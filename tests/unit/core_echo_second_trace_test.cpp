// Second-trace echoes (core/echo/second_trace.hpp) and their rejection by bottom detection
// (core/detection/bottom_detector.cpp): the stagger law, the false echo's range and its absence on
// the first ping, and the detector's verdict with and without a stagger.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/detection/bottom_detector.hpp"
#include "core/echo/engine.hpp"
#include "core/echo/second_trace.hpp"
#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

TEST(SecondTrace, StaggerAlternatesTheIntervals) {
  // Odd transmissions leave s late: T + s into an odd ping, T - s into an even one; two intervals
  // always span 2T (a two-interval stagger cannot move the third trace).
  EXPECT_DOUBLE_EQ(transmit_span_s(1, 1, 0.5, 0.05), 0.55);
  EXPECT_DOUBLE_EQ(transmit_span_s(2, 1, 0.5, 0.05), 0.45);
  EXPECT_DOUBLE_EQ(transmit_span_s(7, 1, 0.5, 0.05), 0.55);
  EXPECT_DOUBLE_EQ(transmit_span_s(7, 2, 0.5, 0.05), 1.0);
  EXPECT_DOUBLE_EQ(transmit_span_s(8, 3, 0.5, 0.05), 1.45);
  // At most the interval less the receive window; nothing without a fraction.
  EXPECT_DOUBLE_EQ(ping_stagger_for_s(0.5, 0.267, 0.1), 0.05);
  EXPECT_NEAR(ping_stagger_for_s(1.117, 1.067, 0.1), 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(ping_stagger_for_s(0.5, 0.267, 0.0), 0.0);
}

TEST(SecondTrace, SpansOnlyWhereTheEchoReachesTheWindow) {
  ChannelSettings ch = channel(50000, 12, 1e-3, 0.0, 200.0, 1000);
  ch.ping_interval_s = 0.5;
  ch.ping_stagger_s = 0.05;
  // 457.5 m, its echo taken to end at 915 m: the previous transmission's whole echo (arriving
  // 0.61 - 0.55 = 0.06 s in), and the tail beyond 750 m of the one before (1.22 - 1.0 = 0.22 s of
  // it falls in the 0.267 s window); ending at 700 m only the first.
  auto s = second_trace_spans_s(ch, 5, 457.5, 915.0, 1500.0);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0], 0.55);
  EXPECT_DOUBLE_EQ(s[1], 1.0);
  s = second_trace_spans_s(ch, 5, 457.5, 700.0, 1500.0);
  ASSERT_EQ(s.size(), 1u);
  // Not before the first transmission; none without a schedule.
  EXPECT_TRUE(second_trace_spans_s(ch, 0, 457.5, 915.0, 1500.0).empty());
  ch.ping_interval_s = 0.0;
  EXPECT_TRUE(second_trace_spans_s(ch, 5, 457.5, 915.0, 1500.0).empty());
}

namespace {

/// Leading edge of the strongest echo of a ping (m): the first sample within 20 dB of its maximum.
double strongest_edge_m(const Ping& p) {
  std::size_t kp = 0;
  for (std::size_t k = 0; k < p.samples_db.size(); ++k)
    if (p.samples_db[k] > p.samples_db[kp]) kp = k;
  std::size_t k = kp;
  while (k > 0 && p.samples_db[k - 1] >= p.samples_db[kp] - 20.0f) --k;
  return p.range_start_m + static_cast<double>(k) * p.range_step_m;
}

}  // namespace

TEST(SecondTrace, EngineDrawsThePreviousBottomAtItsAliasedRange) {
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l1;
  cfg.default_sediment = "rock";
  const auto engine = EchoEngine::create(cfg);
  ChannelSettings ch = channel(50000, 12, 1e-3, 0.0, 200.0, 1000);
  ch.gain = 9;
  ch.ping_interval_s = 0.5;
  ch.ping_stagger_s = 0.05;
  ShipRng rng(3);
  PingInput in = flat_input(457.5, 2.5);
  in.water.true_sound_speed_mps = 1500.0;
  for (std::uint64_t k = 1; k <= 4; ++k) {
    in.ping_number = k;
    const Ping p = engine.ping(in, ch, rng);
    const double want = 457.5 - 1500.0 * transmit_span_s(k, 1, 0.5, 0.05) / 2.0;  // 45 m, 120 m
    EXPECT_NEAR(strongest_edge_m(p), want, 0.5) << k;
  }
  // Without a schedule (interval 0) the window holds noise only: no sample 20 dB over the median.
  ch.ping_interval_s = 0.0;
  in.ping_number = 3;
  const Ping quiet = engine.ping(in, ch, rng);
  std::vector<float> v = quiet.samples_db;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  for (float x : quiet.samples_db) EXPECT_LT(x, v[v.size() / 2] + 20.0f);
}

TEST(SecondTrace, DetectorRejectsAnEchoThatMovesWithTheInterval) {
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l1;
  cfg.default_sediment = "rock";
  const auto engine = EchoEngine::create(cfg);
  ShipRng rng(5);
  auto run = [&](double depth_m, double stagger_s) {
    ChannelSettings ch = channel(50000, 12, 1e-3, 0.0, 200.0, 1000);
    ch.gain = 9;
    ch.ping_interval_s = 0.5;
    ch.ping_stagger_s = stagger_s;
    BottomDetector det;
    std::vector<std::optional<double>> out;
    PingInput in = flat_input(depth_m - 2.5, 2.5);
    in.water.true_sound_speed_mps = 1500.0;
    for (std::uint64_t k = 1; k <= 8; ++k) {
      in.ping_number = k;
      out.push_back(det.update(engine.ping(in, ch, rng)).depth_below_transducer_m);
    }
    return out;
  };
  // Staggered: the false echo at 45 / 120 m is never a depth.
  for (const auto& d : run(460.0, 0.05)) EXPECT_FALSE(d.has_value()) << *d;
  // Unstaggered: it stays at 457.5 - 375 = 82.5 m and is taken for the bottom (what the stagger is for).
  const auto plain = run(460.0, 0.0);
  ASSERT_TRUE(plain.back().has_value());
  EXPECT_NEAR(*plain.back(), 82.5, 1.0);
  // A true bottom with the stagger: no depth on the first ping (nothing to compare with), then found.
  const auto real = run(100.0, 0.05);
  EXPECT_FALSE(real.front().has_value());
  for (std::size_t i = 1; i < real.size(); ++i) {
    ASSERT_TRUE(real[i].has_value()) << i;
    EXPECT_NEAR(*real[i], 97.5, 2.5);
  }
}

TEST(SecondTrace, EarlierMultiplesAndLayersFollowTheirStages) {
  // Rock 247.5 m below a 2.5 m transducer, the 200 m scale at T = 0.5 s, s = 0.05 s: the bottom
  // reaches no window, its first multiple (497.5 m) lands at 497.5 - 412.5 = 85 m on odd pings.
  // With multiples.count 1 (none drawn) nothing does. A layer at 390-410 m over 3000 m of water
  // is drawn at 50-70 m on even pings only when the scene has it (an L2 phenomenon).
  auto peak_near = [](const Ping& p, double lo_m, double hi_m) {
    float top = -1e9f;
    for (std::size_t k = 0; k < p.samples_db.size(); ++k) {
      const double r = p.range_start_m + static_cast<double>(k) * p.range_step_m;
      if (r >= lo_m && r <= hi_m) top = std::max(top, p.samples_db[k]);
    }
    return top;
  };
  ChannelSettings ch = channel(50000, 12, 1e-3, 0.0, 200.0, 1000);
  ch.gain = 9;
  ch.ping_interval_s = 0.5;
  ch.ping_stagger_s = 0.05;
  PingInput in = flat_input(247.5, 2.5);
  in.ping_number = 1;
  for (const int count : {1, 2}) {
    EchoConfig cfg;
    cfg.fidelity = Fidelity::l1;
    cfg.default_sediment = "rock";
    cfg.multiples.count = count;
    const auto engine = EchoEngine::create(cfg);
    ShipRng rng(3);
    const Ping p = engine.ping(in, ch, rng);
    const float at_85 = peak_near(p, 84.0, 87.0), before = peak_near(p, 60.0, 80.0);
    if (count == 1) EXPECT_LT(at_85, before + 3.0f) << "a false echo with no multiples drawn";
    else EXPECT_GT(at_85, before + 20.0f) << "no false second bottom at 85 m";
  }
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l2;
  cfg.default_sediment = "medium-sand";
  const auto bare = EchoEngine::create(cfg);
  VolumeLayer layer;
  layer.depth_m = 400.0;
  layer.thickness_m = 20.0;
  layer.sv_db = -55.0;
  cfg.phenomena.layers = {layer};
  const auto layered = EchoEngine::create(cfg);
  PingInput deep = flat_input(2997.5, 2.5);
  for (std::uint64_t k = 1; k <= 2; ++k) {
    deep.ping_number = k;
    ShipRng r1(4), r2(4);
    const Ping a = bare.ping(deep, ch, r1), b = layered.ping(deep, ch, r2);
    const float diff = peak_near(b, 55.0, 65.0) - peak_near(a, 55.0, 65.0);
    if (k % 2) EXPECT_LT(std::fabs(diff), 0.01f) << "the layer on an odd ping";
    else EXPECT_GT(diff, 20.0f) << "no earlier layer at 50-70 m on an even ping";
  }
}
