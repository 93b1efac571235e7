#include <gtest/gtest.h>

#include "core/chart/synthetic_world.hpp"
#include "core/sounder/sounding.hpp"

using namespace echotwin::core;

TEST(Sounding, DepthBelowTransducerIsChartDepthMinusDraft) {
  const Scene scene = embedded_default_scene();
  SyntheticWorld w;
  OwnShipTracker t;
  const GeoPoint p = w.frame().to_geo({-3000.0, -3000.0});
  t.set_position(p, 100.0);
  const Sounding s = sound(t.state(), w, scene, 100.5);
  ASSERT_TRUE(s.depth_below_transducer_m);
  const double chart = w.sample(p)->depth_below_chart_datum_m;
  EXPECT_NEAR(*s.depth_below_transducer_m, chart - 2.5, 1e-12);
  EXPECT_NEAR(*s.depth_below_surface_m(), chart, 1e-12);
  EXPECT_NEAR(*s.depth_below_keel_m(), chart - 3.2, 1e-12);
  EXPECT_NEAR(s.dpt_offset_m(), -0.7, 1e-12);  // keel reference: negative
  EXPECT_EQ(s.range_m, 50.0);
  EXPECT_FALSE(s.shallow_alarm);
}

TEST(Sounding, ShallowAlarmOverTheShoal) {
  const Scene scene = embedded_default_scene();
  SyntheticWorld w;
  OwnShipTracker t;
  t.set_position(w.frame().to_geo(w.params().shoal_centre), 0.0);
  const Sounding s = sound(t.state(), w, scene, 0.0);
  ASSERT_TRUE(s.depth_below_transducer_m);
  EXPECT_NEAR(*s.depth_below_transducer_m, 3.5, 1e-6);
  EXPECT_TRUE(s.shallow_alarm);
}

TEST(Sounding, NoDepthWithoutFreshPositionOrChart) {
  const Scene scene = embedded_default_scene();
  SyntheticWorld w;
  OwnShipTracker t;
  EXPECT_EQ(sound(t.state(), w, scene, 0.0).no_depth, NoDepthReason::no_position);
  t.set_position({50.1, -10.1}, 0.0);
  const Sounding stale = sound(t.state(), w, scene, 5.1);
  EXPECT_EQ(stale.no_depth, NoDepthReason::stale_position);
  EXPECT_FALSE(stale.depth_below_transducer_m);
  t.set_position({40.0, -10.1}, 10.0);
  EXPECT_EQ(sound(t.state(), w, scene, 10.0).no_depth, NoDepthReason::no_chart_data);
}

TEST(Sounding, WaterlineOffsetIsPositive) {
  Scene scene = embedded_default_scene();
  scene.device.dpt_offset = DptOffsetRef::waterline;
  SyntheticWorld w;
  OwnShipTracker t;
  t.set_position({50.1, -10.1}, 0.0);
  EXPECT_DOUBLE_EQ(sound(t.state(), w, scene, 0.0).dpt_offset_m(), 2.5);
}

#include "core/chart/chart_stack.hpp"
#include "core/geo/local_frame.hpp"

TEST(Sounding, TideAddsToTheChartDepth) {
  Scene scene = embedded_default_scene();
  scene.tide.points = {TidePoint{0.0, 1.25}};
  ChartStack stack = make_chart_stack(scene);
  SyntheticWorld w;
  OwnShipTracker t;
  const GeoPoint p = w.frame().to_geo({-3000.0, -3000.0});
  t.set_position(p, 10.0);
  const Sounding s = sound(t.state(), stack, scene, 10.0);
  ASSERT_TRUE(s.depth_below_transducer_m);
  EXPECT_NEAR(*s.depth_below_transducer_m, w.sample(p)->depth_below_chart_datum_m + 1.25 - 2.5, 1e-9);
}

TEST(Sounding, ChartIsReadUnderTheTransducerNotTheAntenna) {
  Scene scene = embedded_default_scene();
  scene.transducer.lever_arm_m = LeverArm{100.0, 0.0, 0.0};  // 100 m forward of the antenna
  SyntheticWorld w;
  OwnShipTracker t;
  const GeoPoint antenna = w.frame().to_geo({-100.0, -3000.0});
  t.set_position(antenna, 0.0);
  // Without a heading the arm's direction is unknown: read under the antenna.
  EXPECT_NEAR(*sound(t.state(), w, scene, 0.0).depth_below_transducer_m,
              w.sample(antenna)->depth_below_chart_datum_m - 2.5, 1e-9);
  t.set_heading(90.0, 0.0);  // heading east: the transducer is 100 m east, over deeper water
  const Sounding s = sound(t.state(), w, scene, 0.0);
  EXPECT_NEAR(*s.depth_below_transducer_m, w.depth_at_local_m({0.0, -3000.0}) - 2.5, 0.01);
  EXPECT_NEAR(w.frame().to_local(*s.position).east_m, 0.0, 0.05);
}
