#include <gtest/gtest.h>

#include <cmath>

#include "core/chart/chart_stack.hpp"
#include "core/chart/synthetic_world.hpp"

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
