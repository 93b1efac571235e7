// The receiver (docs/model.md "Receiver"): source level and beam width per frequency from the
// scene's channel table, the scene keys read strictly, the TVG held at its range, the ceiling,
// the noise bandwidth from the receiver and the transducer's Q, and TVG off alike for every
// contribution.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/scene/scene.hpp"
#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {
const std::string head = R"({"schema": "echotwin.scene/1", )";

double max_db(const Ping& p) { return *std::max_element(p.samples_db.begin(), p.samples_db.end()); }
}  // namespace

TEST(EchoReceiver, SourceLevelAndBeamPerFrequency) {
  // Defaults: 1 kW, eta 0.5; DI of the piston with 30 / 10 deg (ka = 1.6137 / sin(w / 2)):
  // 170.8 + 30 - 3.01 + 15.90 = 213.7 dB and + 25.35 = 223.1 dB (acoustics.md §1.1, §1.4).
  const EchoConfig cfg;
  ChannelSettings ch;
  ch.frequency_hz = 50000.0;
  const auto lo = cfg.transducer_channel(ch, 12.0);
  ch.frequency_hz = 200000.0;
  const auto hi = cfg.transducer_channel(ch, 12.0);
  EXPECT_DOUBLE_EQ(lo.beam_width_deg, 30.0);
  EXPECT_DOUBLE_EQ(hi.beam_width_deg, 10.0);
  EXPECT_NEAR(lo.source_level_db, 213.7, 0.05);
  EXPECT_NEAR(hi.source_level_db, 223.1, 0.05);
  // A frequency the table does not list keeps the transducer's width and the channel's level.
  ch.frequency_hz = 38000.0;
  const auto other = cfg.transducer_channel(ch, 12.5);
  EXPECT_DOUBLE_EQ(other.beam_width_deg, 12.5);
  EXPECT_DOUBLE_EQ(other.source_level_db, ChannelSettings{}.source_level_db);
}

TEST(EchoReceiver, SceneKeys) {
  // A scene that states one beam width keeps it on every frequency it does not list.
  const Scene one = parse_scene(head + R"("transducer": {"beam_width_deg": 12}})", "s.json", ".");
  ChannelSettings ch;
  ch.frequency_hz = 200000.0;
  EXPECT_DOUBLE_EQ(one.echo.transducer_channel(ch, one.transducer.beam_width_deg).beam_width_deg, 12.0);
  const Scene listed = parse_scene(head + R"("transducer": {"beam_width_deg": 12}, "phenomena": {
      "channels": [{"frequency_hz": 200000, "beam_width_deg": 7, "transmit_power_w": 100}],
      "receiver": {"tvg_max_db": 90, "ceiling_db": 0}}})", "s.json", ".");
  const auto c = listed.echo.transducer_channel(ch, listed.transducer.beam_width_deg);
  EXPECT_DOUBLE_EQ(c.beam_width_deg, 7.0);
  EXPECT_NEAR(c.source_level_db, 170.8 + 20.0 - 3.0103 + 20.0 * std::log10(1.6137 / std::sin(3.5 * M_PI / 180.0)), 0.05);
  EXPECT_DOUBLE_EQ(listed.echo.receiver.tvg_max_db, 90.0);
  EXPECT_DOUBLE_EQ(listed.echo.receiver.ceiling_db, 0.0);
  auto what = [](const std::string& j) {
    try {
      parse_scene(j, "bad.json", ".");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(what(head + R"("phenomena": {"receiver": {"ceiling_db": 500}}})").find("/phenomena/receiver/ceiling_db"), std::string::npos);
  EXPECT_NE(what(head + R"("phenomena": {"channels": [{"beam_width_deg": 7}]}})").find("/phenomena/channels/0/frequency_hz"), std::string::npos);
  EXPECT_NE(what(head + R"("phenomena": {"channels": [{"frequency_hz": 50000, "power": 1}]}})").find("power"), std::string::npos);
}

TEST(EchoReceiver, TvgHeldAtItsRangeAndTheCeiling) {
  // 1 MHz over 5 km: the uncapped law is thousands of dB (it overflowed to the -200 dB floor);
  // held at 120 dB the far noise stays finite and visible, and nothing exceeds the ceiling.
  const auto engine = EchoEngine::create(EchoConfig{});
  ShipRng rng(1);
  auto ch = channel(1e6, 12, 2e-3, 0.0, 5000.0, 1000);
  ch.gain = 9;
  const Ping p = engine.ping(flat_input(3000.0, 2.5), ch, rng);
  EXPECT_LE(max_db(p), EchoConfig{}.receiver.ceiling_db);
  EXPECT_GT(p.samples_db.back(), -150.0);
  // The far noise is flat once the TVG is held (received noise is constant in time).
  EXPECT_NEAR(p.samples_db[900], p.samples_db[999], 0.01);
}

TEST(EchoReceiver, NoiseBandwidthFromReceiverAndTransducer) {
  // Noise only (no seabed): 10 log B moves the noise. Matched receiver (1/tau = 3.33 kHz at 0.3 ms)
  // with the transducer's f/Q = 3.33 kHz at 50 kHz, Q = 15: B = 3.33 / sqrt 2 kHz (-1.5 dB re
  // 1/tau); a 33.3 kHz receiver: B = 3.32 kHz (10 log(33.3/sqrt(1 + 100) / (3.33/sqrt 2)) = +1.5
  // dB); Q = 0 (no transducer limit) and the matched receiver: 1/tau.
  auto noise_db = [](double bw_hz, double q) {
    EchoConfig c;
    c.receiver_bandwidth_hz = bw_hz;
    c.transducer_q = q;
    PingInput in = flat_input(100.0);
    in.seabed_depth_below_surface_m.reset();
    ShipRng rng(1);
    // L1 noise is the mean, TVG'd: any one sample compares the bandwidths.
    return static_cast<double>(EchoEngine::create(c).ping(in, channel(50e3, 30, 0.3e-3, 0.0, 50.0, 500), rng).samples_db[250]);
  };
  const double matched = noise_db(0.0, 15.0), wide = noise_db(33333.3, 15.0), no_q = noise_db(0.0, 0.0);
  EXPECT_NEAR(no_q - matched, 10.0 * std::log10(std::sqrt(2.0)), 0.05);
  EXPECT_NEAR(wide - matched, 10.0 * std::log10(std::sqrt(2.0) / std::sqrt(1.0 + 0.01)), 0.05);
}

TEST(EchoReceiver, TvgOffIsAlikeForLayersAndBottom) {
  // A layer's Sv and the bottom lose the same 20 log R + 2 alpha R with TVG off.
  EchoConfig cfg;
  cfg.fidelity = Fidelity::l2;
  VolumeLayer layer;
  layer.depth_m = 40.0;
  layer.thickness_m = 10.0;
  layer.sv_db = -40.0;
  cfg.phenomena.layers = {layer};
  const auto engine = EchoEngine::create(cfg);
  auto ch = channel(50e3, 30, 0.3e-3, 0.0, 100.0, 1000);
  ShipRng r1(1), r2(1);
  const Ping on = engine.ping(flat_input(80.0), ch, r1);
  ch.tvg = false;
  const Ping off = engine.ping(flat_input(80.0), ch, r2);
  const double step = on.range_step_m;
  auto law_minus = [&](std::size_t k) {
    const double r = on.range_start_m + static_cast<double>(k) * step;
    return (on.samples_db[k] - off.samples_db[k]) - 20.0 * std::log10(r);
  };
  // Both inside the layer (40 m) and at the bottom (80 m) the difference is the law; its 2 alpha R
  // part is 2 x 0.015 dB/m x R at 50 kHz: 1.2 and 2.4 dB.
  const double at_layer = law_minus(static_cast<std::size_t>((40.0 - on.range_start_m) / step));
  const double at_bottom = law_minus(static_cast<std::size_t>((80.2 - on.range_start_m) / step));
  EXPECT_NEAR(at_bottom / at_layer, 80.2 / 40.0, 0.1);
  EXPECT_GT(at_layer, 0.5);
  EXPECT_LT(at_layer, 2.5);
}
