#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "core/chart/chart_stack.hpp"
#include "core/chart/route_depth_source.hpp"
#include "core/chart/synthetic_world.hpp"
#include "core/geo/local_frame.hpp"

using namespace echotwin::core;

TEST(SyntheticWorld, ShoalPeakHasItsDocumentedDepthAndRock) {
  SyntheticWorld w;
  const auto peak = w.frame().to_geo(w.params().shoal_centre);
  auto s = w.sample(peak);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->depth_below_chart_datum_m, 6.0, 1e-6);
  EXPECT_EQ(s->sediment, "rock");
  EXPECT_LT(s->slope_deg, 0.01);  // the top of a smooth mound is flat
}

TEST(SyntheticWorld, RegionalSlopeDeepensEastward) {
  SyntheticWorld w;
  // Far from the shoal and channel the depth is 30 + 15 tanh(E / 1500).
  for (double e : {-3000.0, -1500.0, 0.0, 1500.0, 3000.0}) {
    const EastNorth en{e, -3000.0};
    EXPECT_NEAR(w.depth_at_local_m(en), 30.0 + 15.0 * std::tanh(e / 1500.0), 1e-9) << e;
  }
  auto west = w.sample(w.frame().to_geo({-3000, -3000}));
  auto east = w.sample(w.frame().to_geo({3000, -3000}));
  EXPECT_EQ(west->sediment, "medium-sand");
  EXPECT_EQ(east->sediment, "clay");
  // At E = 0 the gradient is 15/1500 = 0.01, i.e. 0.573 degrees, deepening toward 090.
  auto mid = w.sample(w.frame().to_geo({0.0, -3000}));
  EXPECT_NEAR(mid->slope_deg, std::atan(0.01) * 180 / M_PI, 1e-4);
  EXPECT_NEAR(mid->slope_azimuth_deg, 90.0, 0.1);
}

TEST(SyntheticWorld, ChannelIsDredgedToItsDepthWithSilt) {
  SyntheticWorld w;
  auto c = w.sample(w.frame().to_geo({-600.0, -2000.0}));
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->depth_below_chart_datum_m, 28.0, 1e-9);
  EXPECT_EQ(c->sediment, "silt");
  // Outside the taper the natural bed returns.
  EXPECT_NEAR(w.depth_at_local_m({-800.0, -2000.0}), 30.0 + 15.0 * std::tanh(-800.0 / 1500.0), 1e-9);
}

TEST(SyntheticWorld, NoDataOutsideCoverageNeverZero) {
  SyntheticWorld w;
  EXPECT_FALSE(w.sample({51.0, -10.1}));
  EXPECT_FALSE(w.sample({-50.1, 170.0}));
}

TEST(SyntheticWorld, DepthIsPositiveAndFiniteEverywhere) {
  SyntheticWorld w;
  for (double e = -20000; e <= 20000; e += 97.0)
    for (double n = -20000; n <= 20000; n += 101.0) {
      const double d = w.depth_at_local_m({e, n});
      ASSERT_TRUE(std::isfinite(d));
      ASSERT_GE(d, 6.0 - 1e-9) << e << "," << n;
    }
}

TEST(ChartStack, FirstCoveringSourceWins) {
  Scene scene;
  ChartStack stack = make_chart_stack(scene);
  ASSERT_EQ(stack.size(), 1u);
  auto s = stack.sample({50.10, -10.10});
  ASSERT_TRUE(s);
  EXPECT_EQ(s->source, "builtin");
  EXPECT_FALSE(stack.sample({10.0, 10.0}));
}

TEST(SyntheticWorld, SceneFeaturesPlaceShoalsChannelsWrecksAndSediments) {
  SyntheticWorldParams p;
  p.extra_shoals.push_back({{-3000.0, 3000.0}, 4.0, 100.0, 120.0});
  p.extra_channels.push_back({{2000.0, -4000.0}, {4000.0, -2000.0}, 50.0, 30.0, 60.0, "fine-sand"});
  p.wrecks.push_back({{-2000.0, -4000.0}, 7.0});
  p.sediment_zones.push_back({{-5000.0, -5000.0}, 400.0, "sand-gravel"});
  const SyntheticWorld w(p);
  EXPECT_NEAR(w.depth_at_local_m({-3000.0, 3000.0}), 4.0, 1e-9);
  EXPECT_EQ(w.sediment_at_local({-3000.0, 3050.0}), "rock");
  // On the diagonal channel the bed is dredged to 60 m, deeper than the regional 30 + 15 tanh(E/1500).
  EXPECT_NEAR(w.depth_at_local_m({3000.0, -3000.0}), 60.0, 1e-9);
  EXPECT_EQ(w.sediment_at_local({3000.0, -3000.0}), "fine-sand");
  EXPECT_EQ(w.sediment_at_local({-5000.0, -5100.0}), "sand-gravel");
  const auto t = w.point_targets();
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].kind, "wreck");
  EXPECT_NEAR(*t[0].depth_below_chart_datum_m, w.depth_at_local_m({-2000.0, -4000.0}) - 7.0, 1e-9);
  // The default world is unchanged by the new parameters.
  EXPECT_TRUE(SyntheticWorld().point_targets().empty());
}

TEST(SyntheticWorld, SlopeAzimuthTurnsTheRegionalSlope) {
  SyntheticWorldParams p;
  p.slope_azimuth_deg = 0.0;  // deepening to the north
  const SyntheticWorld w(p);
  const auto s = w.sample(w.frame().to_geo({-3000.0, 0.0}));
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->depth_below_chart_datum_m, 30.0, 1e-6);
  EXPECT_NEAR(s->slope_azimuth_deg, 0.0, 0.1);
}

TEST(RouteDepthSource, FollowsTheSeedsSinusoidalLaw) {
  // Li et al. 2024: sigma = sin(pi m / 2n) for the m-th of n steps between two depth points.
  EXPECT_DOUBLE_EQ(sinusoidal_factor(0, 10), 0.0);
  EXPECT_DOUBLE_EQ(sinusoidal_factor(10, 10), 1.0);
  EXPECT_NEAR(sinusoidal_factor(5, 10), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(sinusoidal_factor(1, 3), 0.5, 1e-15);  // sin(pi/6)

  const GeoPoint a{50.0, -10.0};
  const GeoPoint b = geodesic_direct(a, 90.0, 1000.0).point;
  const GeoPoint c = geodesic_direct(b, 0.0, 1000.0).point;
  const RouteDepthSource r({{a, 10.0}, {b, 20.0}, {c, 14.0}}, 100.0, "clay");
  for (int m = 0; m <= 6; ++m) {
    const GeoPoint p = geodesic_direct(a, 90.0, 1000.0 * m / 6.0).point;
    const auto s = r.sample(p);
    ASSERT_TRUE(s);
    EXPECT_NEAR(s->depth_below_chart_datum_m, 10.0 + 10.0 * std::sin(M_PI * m / 12.0), 1e-3) << m;
    EXPECT_EQ(s->sediment, "clay");
  }
  // Second leg decreases: D = 20 + (14 - 20) sigma; the slope deepens back toward b (south).
  const auto mid2 = r.sample(geodesic_direct(b, 0.0, 500.0).point);
  ASSERT_TRUE(mid2);
  EXPECT_NEAR(mid2->depth_below_chart_datum_m, 20.0 - 6.0 * std::sqrt(0.5), 1e-3);
  EXPECT_NEAR(mid2->slope_azimuth_deg, 180.0, 0.5);
  // 50 m off the route is covered, 150 m off is not.
  EXPECT_TRUE(r.sample(geodesic_direct(geodesic_direct(a, 90.0, 500.0).point, 180.0, 50.0).point));
  EXPECT_FALSE(r.sample(geodesic_direct(geodesic_direct(a, 90.0, 500.0).point, 180.0, 150.0).point));
}

TEST(TideModel, ConstantTableAndHold) {
  EXPECT_EQ(TideModel{}.height_above_chart_datum_m(123.0), 0.0);
  EXPECT_EQ((TideModel{{{0.0, 1.2}}}).height_above_chart_datum_m(1e9), 1.2);
  const TideModel t{{{100.0, 0.5}, {200.0, 2.5}, {400.0, 1.5}}};
  EXPECT_DOUBLE_EQ(t.height_above_chart_datum_m(50.0), 0.5);
  EXPECT_DOUBLE_EQ(t.height_above_chart_datum_m(150.0), 1.5);
  EXPECT_DOUBLE_EQ(t.height_above_chart_datum_m(300.0), 2.0);
  EXPECT_DOUBLE_EQ(t.height_above_chart_datum_m(500.0), 1.5);
}

TEST(ChartStack, PriorityOrderAndPointTargetsOfAllSources) {
  ChartStack stack;
  const GeoPoint a{50.10, -10.10};
  const GeoPoint b = geodesic_direct(a, 90.0, 1000.0).point;
  stack.add(std::make_unique<RouteDepthSource>(std::vector<RouteDepthPoint>{{a, 3.0}, {b, 3.0}}, 50.0));
  SyntheticWorldParams p;
  p.wrecks.push_back({{0.0, 0.0}, 2.0});
  stack.add(std::make_unique<SyntheticWorld>(p));
  EXPECT_EQ(stack.sample(a)->source, "route_depths");  // first source covering the point wins
  EXPECT_EQ(stack.sample(geodesic_direct(a, 0.0, 500.0).point)->source, "builtin");
  EXPECT_EQ(stack.point_targets().size(), 1u);
}

TEST(CorridorGrid, AgreesWithTheSourceAndFallsBackOffTheCorridor) {
  Scene scene;
  scene.chart_grid.mode = ChartGridConfig::Mode::on;
  scene.chart_grid.cell_m = 5.0;
  scene.chart_grid.corridor_half_width_m = 200.0;
  const SyntheticWorld w;
  scene.route.waypoints = {w.frame().to_geo({-2000.0, 0.0}), w.frame().to_geo({2000.0, 600.0})};
  scene.route.loop = false;
  const ChartStack stack = make_chart_stack(scene);
  ASSERT_NE(stack.grid(), nullptr);
  EXPECT_GT(stack.grid()->tile_count(), 0u);
  double max_err = 0, max_slope_err = 0;
  int from_grid = 0;
  for (int i = 0; i <= 2000; ++i) {
    const EastNorth en{-2000.0 + 2.0 * i + 0.37, 0.15 * (2.0 * i) + 11.0};
    const GeoPoint p = w.frame().to_geo(en);
    const auto direct = w.sample(p);
    double d = 0;
    if (stack.grid()->depth_m(p, d)) {
      ++from_grid;
      max_err = std::max(max_err, std::abs(d - direct->depth_below_chart_datum_m));
      const auto g = stack.grid()->sample(p);
      max_slope_err = std::max(max_slope_err, std::abs(g->slope_deg - direct->slope_deg));
      EXPECT_EQ(g->sediment, direct->sediment);
    }
    EXPECT_NEAR(stack.sample(p)->depth_below_chart_datum_m, direct->depth_below_chart_datum_m, 0.05);
  }
  EXPECT_GT(from_grid, 1800);
  // 5 m cells: the bilinear error peaks in the channel tapers (curvature ~ A (pi/60 m)^2 / 2).
  EXPECT_LT(max_err, 0.05);
  // The cell-wise gradient against the analytic one (degrees): in the tapers d'' h / 2 is about
  // 0.02 m/m, 1.2 degrees; on the open slope it is hundredths.
  EXPECT_LT(max_slope_err, 1.5);
  // 5 km off the route the grid has no tile: the stack answers from the source, exactly.
  const GeoPoint off = w.frame().to_geo({0.0, -5000.0});
  double d = 0;
  EXPECT_FALSE(stack.grid()->depth_m(off, d));
  EXPECT_EQ(stack.sample(off), w.sample(off));
}

TEST(ChartStack, BuiltinOnlySceneBuildsNoGridByDefault) {
  Scene scene = embedded_default_scene();
  EXPECT_EQ(make_chart_stack(scene).grid(), nullptr);
}

namespace {
/// A stack of the builtin world with a grid over a route through it, built in the background.
struct BackgroundGrid {
  Scene scene;
  SyntheticWorld w;
  BackgroundGrid(double half_width_m, double length_m) {
    scene.chart_grid.mode = ChartGridConfig::Mode::on;
    scene.chart_grid.cell_m = 5.0;
    scene.chart_grid.corridor_half_width_m = half_width_m;
    scene.route.waypoints = {w.frame().to_geo({-length_m / 2, 0.0}), w.frame().to_geo({length_m / 2, 600.0})};
    scene.route.loop = false;
  }
};
}  // namespace

TEST(ChartStack, BackgroundGridAnswersFromTheSourcesUntilReadyThenFromTheGrid) {
  BackgroundGrid g(200.0, 4000.0);
  set_chart_grid_in_background(true);
  ChartStack stack = make_chart_stack(g.scene);
  set_chart_grid_in_background(false);
  const GeoPoint p = g.w.frame().to_geo({100.37, 26.0});
  const auto direct = g.w.sample(p);
  // Queries while it builds (from this thread, as pings do) get the sources' answer.
  bool saw_building = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!stack.grid() && std::chrono::steady_clock::now() < deadline) {
    saw_building = saw_building || stack.grid_building();
    EXPECT_NEAR(stack.sample(p)->depth_below_chart_datum_m, direct->depth_below_chart_datum_m, 0.05);
  }
  ASSERT_NE(stack.grid(), nullptr) << "the background build never finished";
  EXPECT_FALSE(stack.grid_building());
  EXPECT_TRUE(saw_building || stack.grid()->tile_count() > 0);
  // The same grid a build on this thread makes, and the stack now answers from it.
  ChartStack fg = make_chart_stack(g.scene);
  ASSERT_NE(fg.grid(), nullptr);
  EXPECT_EQ(stack.grid()->tile_count(), fg.grid()->tile_count());
  double a = 0, b = 0;
  ASSERT_TRUE(stack.grid()->depth_m(p, a));
  ASSERT_TRUE(fg.grid()->depth_m(p, b));
  EXPECT_EQ(a, b);
  EXPECT_EQ(stack.sample(p), fg.sample(p));
  // Moved while built: the grid goes with it.
  ChartStack moved = std::move(stack);
  EXPECT_EQ(moved.sample(p), fg.sample(p));
}

TEST(ChartStack, ABackgroundBuildStopsWhenTheStackGoesAway) {
  // 200 km of a 4 km wide corridor at 5 m (32 M nodes, tens of seconds to build whole); the stack
  // is dropped at once.
  BackgroundGrid g(2000.0, 200000.0);
  set_chart_grid_in_background(true);
  const auto t0 = std::chrono::steady_clock::now();
  {
    ChartStack stack = make_chart_stack(g.scene);
    EXPECT_EQ(stack.grid(), nullptr);
    EXPECT_TRUE(stack.grid_building());
  }
  set_chart_grid_in_background(false);
  // Stopped at its next tile (129 x 129 nodes of the builtin world: milliseconds), not after the
  // whole corridor. Not a speed measure: a bound far below the whole build, with room for a
  // loaded machine.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}
