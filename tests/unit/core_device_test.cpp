#include <gtest/gtest.h>

#include <cmath>

#include "core/sounder/device.hpp"

using namespace echotwin::core;

namespace {

Ping ping_at(double t_s, const ChannelSettings& ch, std::uint64_t n = 0) {
  Ping p;
  p.number = n;
  p.t_s = t_s;
  p.settings = ch;
  p.range_start_m = ch.shift_m;
  p.range_step_m = ch.range_m / static_cast<double>(ch.samples);
  p.samples_db.assign(ch.samples, -100.0f);
  return p;
}

Scene scene_with(const std::string& device_json) {
  return parse_scene(R"({"schema":"echotwin.scene/1","ship":{"keel_draft_m":3.2},"transducer":{"draft_m":2.5},"device":)" +
                         device_json + "}",
                     "t.json", ".");
}

}  // namespace

TEST(Device, DefaultScalesIncludeImoScalesAndMeetTheirRates) {
  const SounderDevice dev(embedded_default_scene());
  const auto& scales = dev.settings().range_scales_m;
  EXPECT_NE(std::find(scales.begin(), scales.end(), 20.0), scales.end());
  EXPECT_NE(std::find(scales.begin(), scales.end(), 200.0), scales.end());
  for (double r : scales) {
    const double interval = ping_interval_for_s(r, 0.0, 1500.0, dev.settings().max_ping_rate_hz);
    if (const auto need = imo_min_pings_per_min(r)) {
      EXPECT_GE(60.0 / interval, *need) << r;
    }
    // Never faster than the echo from the bottom of the scale can return.
    EXPECT_GT(interval, 2.0 * r / 1500.0) << r;
  }
  EXPECT_EQ(*imo_min_pings_per_min(20.0), 36.0);
  EXPECT_EQ(*imo_min_pings_per_min(200.0), 12.0);
  EXPECT_FALSE(imo_min_pings_per_min(800.0));
}

TEST(Device, PingIntervalFollowsTheRangeAndShift) {
  // With no rate cap the interval is the two-way travel time plus processing.
  EXPECT_NEAR(ping_interval_for_s(750.0, 0.0, 1500.0, 50.0), 1.0 + ping_processing_s, 1e-12);
  EXPECT_NEAR(ping_interval_for_s(700.0, 50.0, 1500.0, 50.0), 1.0 + ping_processing_s, 1e-12);
  EXPECT_NEAR(ping_interval_for_s(10.0, 0.0, 1500.0, 2.0), 0.5, 1e-12);
  // A rate cap below IMO's rate on the shallow scale is refused at start (the scene parser already
  // refuses max_ping_rate_hz < 0.6; a scene built in code reaches the device's own check).
  Scene slow = embedded_default_scene();
  slow.device.max_ping_rate_hz = 0.5;
  EXPECT_THROW(SounderDevice{slow}, std::invalid_argument);
  slow.device.max_ping_rate_hz = 0.6;
  EXPECT_NO_THROW(SounderDevice{slow});
  // Longer pulses on deeper scales.
  double previous = 0.0;
  for (double r : {5.0, 20.0, 50.0, 100.0, 200.0, 500.0, 800.0}) {
    EXPECT_GE(pulse_length_for_range_s(r), previous);
    previous = pulse_length_for_range_s(r);
  }
}

TEST(Device, ChannelsPerFrequencyModeCarryTheSettings) {
  SounderDevice dev(scene_with(R"({"range_m":20,"gain":7,"shift_m":3,"tvg":false,"samples_per_ping":400,"sound_speed_mps":1480})"));
  auto ch = dev.channels();
  ASSERT_EQ(ch.size(), 1u);
  EXPECT_EQ(ch[0].frequency_hz, 50000.0);
  EXPECT_EQ(ch[0].range_m, 20.0);
  EXPECT_EQ(ch[0].shift_m, 3.0);
  EXPECT_EQ(ch[0].gain, 7);
  EXPECT_FALSE(ch[0].tvg);
  EXPECT_EQ(ch[0].samples, 400u);
  EXPECT_EQ(ch[0].sound_speed_setting_mps, 1480.0);
  EXPECT_EQ(ch[0].pulse_length_s, pulse_length_for_range_s(20.0));
  ASSERT_TRUE(dev.set_frequency_mode(FrequencyMode::high));
  EXPECT_EQ(dev.channels()[0].frequency_hz, 200000.0);
  ASSERT_TRUE(dev.set_frequency_mode(FrequencyMode::dual));
  ch = dev.channels();
  ASSERT_EQ(ch.size(), 2u);
  EXPECT_EQ(ch[0].frequency_hz, 50000.0);
  EXPECT_EQ(ch[1].frequency_hz, 200000.0);
  // One frequency only: dual is refused.
  SounderDevice single(parse_scene(R"({"schema":"echotwin.scene/1","transducer":{"frequencies_hz":[200000]}})", "t", "."));
  EXPECT_FALSE(single.set_frequency_mode(FrequencyMode::dual));
  EXPECT_EQ(single.channels()[0].frequency_hz, 200000.0);
}

TEST(Device, ControlsRefuseOutOfRangeValues) {
  SounderDevice dev(embedded_default_scene());
  EXPECT_FALSE(dev.set_gain(10));
  EXPECT_FALSE(dev.set_gain(-1));
  EXPECT_TRUE(dev.set_gain(0));
  EXPECT_EQ(dev.channels()[0].gain, 0);
  EXPECT_FALSE(dev.select_range(33.0));
  EXPECT_EQ(dev.range_m(), 50.0);
  EXPECT_TRUE(dev.step_range(+1));
  EXPECT_EQ(dev.range_m(), 100.0);
  dev.step_range(+100);
  EXPECT_EQ(dev.range_m(), dev.settings().range_scales_m.back());
  dev.step_range(-100);
  EXPECT_EQ(dev.range_m(), dev.settings().range_scales_m.front());
  EXPECT_FALSE(dev.set_shift_m(-1.0));
  EXPECT_FALSE(dev.set_shift_m(std::nan("")));
}

TEST(Device, AutoRangeFollowsTheBottomWithHysteresis) {
  SounderDevice dev(scene_with(R"({"auto_range":true,"range_m":20})"));
  const auto step = [&](double depth) {
    dev.on_ping(ping_at(0.0, dev.channels()[0]), depth);
    return dev.range_m();
  };
  EXPECT_EQ(step(12.0), 20.0);   // 60 % of 20 m: stays
  EXPECT_EQ(step(18.0), 50.0);   // past 85 %: the smallest scale with the bottom under 75 %
  EXPECT_EQ(step(14.0), 50.0);   // 14 m is above 60 % of 20 m: stays on 50 (no flapping)
  EXPECT_EQ(step(11.0), 20.0);   // under 60 % of 20 m: down
  EXPECT_EQ(step(180.0), 500.0);
  EXPECT_EQ(step(2.0), 5.0);
  dev.on_ping(ping_at(0.0, dev.channels()[0]), std::nullopt);  // lost bottom: keep the scale
  EXPECT_EQ(dev.range_m(), 5.0);
  // Choosing a scale by hand ends auto range.
  EXPECT_TRUE(dev.select_range(200.0));
  EXPECT_FALSE(dev.settings().auto_range);
  EXPECT_EQ(step(2.0), 200.0);
}

TEST(Device, ShallowAlarmRaisesAcknowledgesClearsAndRearms) {
  SounderDevice dev(scene_with(R"({"alarm_depth_m":5})"));
  const auto ch = dev.channels()[0];
  EXPECT_FALSE(dev.acknowledge_alarm());  // nothing to acknowledge
  EXPECT_FALSE(dev.on_ping(ping_at(0, ch), 8.0).shallow_alarm);
  EXPECT_TRUE(dev.on_ping(ping_at(1, ch), 4.0).shallow_alarm);
  EXPECT_TRUE(dev.alarm().audible());
  EXPECT_TRUE(dev.acknowledge_alarm());
  EXPECT_FALSE(dev.alarm().audible());
  EXPECT_TRUE(dev.on_ping(ping_at(2, ch), 4.0).shallow_alarm);  // still shallow: stays raised, muted
  EXPECT_FALSE(dev.alarm().audible());
  EXPECT_TRUE(dev.on_ping(ping_at(3, ch), std::nullopt).shallow_alarm);  // no bottom: unchanged
  EXPECT_TRUE(dev.on_ping(ping_at(4, ch), 5.1).shallow_alarm);           // inside the hysteresis
  EXPECT_FALSE(dev.on_ping(ping_at(5, ch), 5.3).shallow_alarm);          // cleared
  EXPECT_TRUE(dev.on_ping(ping_at(6, ch), 3.0).shallow_alarm);           // re-armed: raised again
  EXPECT_TRUE(dev.alarm().audible());
  EXPECT_EQ(dev.alarm().times_raised(), 2u);
}

TEST(Device, SoundingCarriesDraftAndKeelOffsets) {
  SounderDevice dev(scene_with(R"({"dpt_offset":"keel"})"));
  const Sounding s = dev.on_ping(ping_at(10.0, dev.channels()[0]), 20.0);
  EXPECT_EQ(*s.depth_below_transducer_m, 20.0);
  EXPECT_NEAR(*s.depth_below_surface_m(), 22.5, 1e-12);  // DBS
  EXPECT_NEAR(*s.depth_below_keel_m(), 19.3, 1e-12);     // DBK
  EXPECT_NEAR(s.dpt_offset_m(), -0.7, 1e-12);            // DPT: transducer to keel, negative
  EXPECT_FALSE(s.no_bottom);
  SounderDevice wl(scene_with(R"({"dpt_offset":"waterline"})"));
  EXPECT_NEAR(wl.on_ping(ping_at(10.0, wl.channels()[0]), 20.0).dpt_offset_m(), 2.5, 1e-12);
  const Sounding none = wl.on_ping(ping_at(11.0, wl.channels()[0]), std::nullopt);
  EXPECT_TRUE(none.no_bottom);
  EXPECT_FALSE(none.depth_below_surface_m());
}

TEST(Device, HistoryHoldsFifteenMinutesAndStaysBounded) {
  SounderDevice dev(embedded_default_scene());
  const auto ch = dev.channels()[0];
  const double dt = dev.ping_interval_s();
  const int pings = static_cast<int>(2000.0 / dt);  // 33 min of pings
  for (int i = 0; i < pings; ++i) dev.on_ping(ping_at(1000.0 + i * dt, ch, i), 30.0);
  const auto& h = dev.history();
  EXPECT_GE(h.span_s(), 900.0 - dt);
  EXPECT_LE(h.span_s(), 900.0);
  EXPECT_LE(h.size(), h.max_columns());
  EXPECT_EQ(h.newest().ping_number, static_cast<std::uint64_t>(pings - 1));
  // A bounded ring: a ping flood at one time cannot grow it past max_columns.
  EchogramHistory small(900.0, 10);
  for (int i = 0; i < 100; ++i) small.push(ping_at(5.0, ch, i), std::nullopt);
  EXPECT_EQ(small.size(), 10u);
  EXPECT_EQ(small.at(0).ping_number, 90u);
}

TEST(Device, HistoryKeepsLevelsToAHundredthOfADecibel) {
  ChannelSettings ch;
  ch.samples = 4;
  Ping p = ping_at(0.0, ch);
  p.samples_db = {-12.345f, 0.0f, 400.0f, std::nanf("")};
  EchogramHistory h;
  h.push(p, 3.0);
  EXPECT_NEAR(h.newest().db(0), -12.35f, 0.006f);
  EXPECT_EQ(h.newest().db(1), 0.0f);
  EXPECT_NEAR(h.newest().db(2), 327.67f, 1e-3f);   // saturates
  EXPECT_NEAR(h.newest().db(3), -327.68f, 1e-3f);  // NaN: the lowest level
  EXPECT_TRUE(h.newest().db_at_range(0.1));
  EXPECT_FALSE(h.newest().db_at_range(-0.1));
  EXPECT_FALSE(h.newest().db_at_range(ch.range_m + 1.0));
}

TEST(Device, LogbookOnePerSecondForTwelveHours) {
  DepthLogbook log;
  Sounding s;
  int recorded = 0;
  for (int i = 0; i < 2 * 13 * 3600; ++i) {  // two soundings a second for 13 h
    s.t_s = 100.0 + i * 0.5;
    s.depth_below_transducer_m = 10.0 + (i % 7);
    recorded += log.record(s);
  }
  EXPECT_EQ(recorded, 13 * 3600);
  EXPECT_EQ(log.size(), static_cast<std::size_t>(12 * 3600));
  EXPECT_EQ(log.entries().front().t_s, log.entries().back().t_s - (12 * 3600 - 1));
  const auto last_minute = log.between(log.entries().back().t_s - 59, log.entries().back().t_s);
  EXPECT_EQ(last_minute.size(), 60u);
  EXPECT_FALSE(log.record(s));  // same second again
}

TEST(Device, DisplayWindowPerMode) {
  SounderDevice dev(scene_with(R"({"range_m":50,"shift_m":5,"zoom_span_m":10})"));
  EXPECT_EQ(dev.display_window(), (DisplayWindow{5.0, 55.0, false, 0.0}));
  dev.on_ping(ping_at(0, dev.channels()[0]), 30.0);
  dev.set_display_mode(DisplayMode::zoom);
  EXPECT_EQ(dev.display_window(), (DisplayWindow{22.5, 32.5, false, 0.0}));
  dev.set_display_mode(DisplayMode::bottom_lock);
  const auto w = dev.display_window();
  EXPECT_TRUE(w.bottom_locked);
  EXPECT_NEAR(w.bottom_m - w.top_m, 10.0, 1e-12);
  EXPECT_EQ(w.locked_bottom_m, 30.0);
  EXPECT_GT(w.locked_bottom_m, w.top_m);
  EXPECT_LT(w.locked_bottom_m, w.bottom_m);
}

TEST(Device, SceneKeysAreStrictAndOldOnesStillWork) {
  const Scene s = scene_with(R"({"range_m":60,"alarm_depth_m":3,"output_interval_s":0.5,"input_timeout_s":2})");
  const auto& sc = s.device.range_scales_m;
  EXPECT_NE(std::find(sc.begin(), sc.end(), 60.0), sc.end());  // a legacy range_m joins the default scales
  EXPECT_TRUE(std::is_sorted(sc.begin(), sc.end()));
  const auto pointer_of = [](const std::string& device) {
    try {
      scene_with(device);
    } catch (const SceneError& e) {
      return e.pointer();
    }
    return std::string("no error");
  };
  EXPECT_EQ(pointer_of(R"({"range_scales_m":[10,20],"range_m":50})"), "/device/range_m");
  EXPECT_EQ(pointer_of(R"({"range_scales_m":[20,10],"range_m":20})"), "/device/range_scales_m/1");
  EXPECT_EQ(pointer_of(R"({"gain":9.5})"), "/device/gain");
  EXPECT_EQ(pointer_of(R"({"gain":10})"), "/device/gain");
  EXPECT_EQ(pointer_of(R"({"frequency_mode":"triple"})"), "/device/frequency_mode");
  EXPECT_EQ(pointer_of(R"({"display_mode":"fish"})"), "/device/display_mode");
  EXPECT_EQ(pointer_of(R"({"history_s":60})"), "/device/history_s");
  EXPECT_EQ(pointer_of(R"({"max_ping_rate_hz":0.1})"), "/device/max_ping_rate_hz");
  EXPECT_EQ(pointer_of(R"({"colour":"red"})"), "/device/colour");
  EXPECT_EQ(pointer_of(R"({"frequency_mode":"dual","display_mode":"bottom_lock","auto_range":true,"tvg":false})"),
            "no error");
}

// --- the operator's panel (issue 20) ---------------------------------------------------------

TEST(DevicePanel, DepthUnitsConvertAndParse) {
  EXPECT_DOUBLE_EQ(depth_in_unit(30.48, DepthUnit::feet), 100.0);
  EXPECT_DOUBLE_EQ(depth_in_unit(18.288, DepthUnit::fathoms), 10.0);
  EXPECT_DOUBLE_EQ(depth_in_unit(12.5, DepthUnit::metres), 12.5);
  for (DepthUnit u : {DepthUnit::metres, DepthUnit::feet, DepthUnit::fathoms})
    EXPECT_EQ(parse_depth_unit(depth_unit_name(u)), u);
  EXPECT_FALSE(parse_depth_unit("yd"));
  EXPECT_FALSE(parse_depth_unit("M"));
}

TEST(DevicePanel, DeepAlarmHasHysteresisAndALostBottomIsNotDeep) {
  EXPECT_FALSE(deep_alarm_condition(false, 49.9, 50.0));
  EXPECT_TRUE(deep_alarm_condition(false, 50.1, 50.0));
  EXPECT_TRUE(deep_alarm_condition(true, 49.9, 50.0));  // inside the 0.2 m hysteresis: holds
  EXPECT_FALSE(deep_alarm_condition(true, 49.7, 50.0));
  EXPECT_FALSE(deep_alarm_condition(true, std::nullopt, 50.0));
}

TEST(DevicePanel, SettersRefuseWhatTheControlApiRefuses) {
  SounderDevice dev(embedded_default_scene());
  const auto before = dev.panel();
  EXPECT_FALSE(dev.set_deep_alarm(true, 0.0));
  EXPECT_FALSE(dev.set_deep_alarm(true, 10001.0));
  EXPECT_FALSE(dev.set_vrm(true, -2.0));
  EXPECT_FALSE(dev.set_advance(3));
  EXPECT_FALSE(dev.set_advance(-1));
  EXPECT_EQ(dev.panel(), before);
  EXPECT_TRUE(dev.set_advance(0));
  EXPECT_TRUE(dev.set_advance(16));
  EXPECT_TRUE(dev.set_vrm(true, 7.5));
  EXPECT_EQ(dev.panel().vrm_depth_m, 7.5);
}

TEST(DevicePanel, OnPingRaisesDeepAndBottomLostWhenSwitchedOn) {
  SounderDevice dev(embedded_default_scene());
  const auto ch = dev.channels().front();
  ASSERT_TRUE(dev.set_deep_alarm(true, 20.0));
  dev.on_ping(ping_at(1.0, ch, 1), 25.0);
  EXPECT_TRUE(dev.deep_alarm_raised());
  dev.on_ping(ping_at(2.0, ch, 2), 19.9);  // within the hysteresis
  EXPECT_TRUE(dev.deep_alarm_raised());
  dev.on_ping(ping_at(3.0, ch, 3), 19.0);
  EXPECT_FALSE(dev.deep_alarm_raised());
  dev.set_bottom_lost_alarm(true);
  for (int i = 0; i < 2; ++i) dev.on_ping(ping_at(4.0 + i, ch, 4 + i), std::nullopt);
  EXPECT_FALSE(dev.bottom_lost_raised());
  dev.on_ping(ping_at(6.0, ch, 6), std::nullopt);
  EXPECT_TRUE(dev.bottom_lost_raised());
  dev.on_ping(ping_at(7.0, ch, 7), 10.0);
  EXPECT_FALSE(dev.bottom_lost_raised());
}

TEST(DevicePanel, EventMarksNumberOneToNinetyNineAndLogInTheRowAfter) {
  SounderDevice dev(embedded_default_scene());
  const auto m = dev.mark_event(100.25, 7);
  EXPECT_EQ(m.number, 1);
  EXPECT_TRUE(event_mark_in_row(m, 101.0));
  EXPECT_FALSE(event_mark_in_row(m, 100.0));
  EXPECT_FALSE(event_mark_in_row(m, 102.0));
  EXPECT_TRUE(event_mark_in_row(EventMark{2, 101.0, 0}, 101.0));
  for (int i = 0; i < 99; ++i) dev.mark_event(101.0 + i, 8);
  EXPECT_EQ(dev.event_marks().size(), event_marks_kept);
  EXPECT_EQ(dev.event_marks().back().number, 1);  // the hundredth mark starts over at 1
  EXPECT_EQ(next_event_number(0), 1);
  EXPECT_EQ(next_event_number(98), 99);
}
