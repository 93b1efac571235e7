#include <gtest/gtest.h>

#include "core/geo/local_frame.hpp"
#include "core/ship/route.hpp"

using namespace echotwin::core;

TEST(Route, SailsGeodesicLegs) {
  // Due east along a parallel: the geodesic's initial azimuth is just under 90 in the north.
  Route r({{50.0, -10.0}, {50.0, -9.9}}, false);
  const double len = geodesic_inverse({50.0, -10.0}, {50.0, -9.9}).distance_m;
  EXPECT_NEAR(r.length_m(), len, 1e-6);
  const auto start = r.pose_at(0);
  EXPECT_NEAR(start.position.lat_deg, 50.0, 1e-12);
  EXPECT_NEAR(start.heading_deg, 90.0, 0.05);
  const auto end = r.pose_at(len + 10);
  EXPECT_TRUE(end.finished);
  EXPECT_NEAR(end.position.lon_deg, -9.9, 1e-9);
}

TEST(Route, LoopWrapsBackToStart) {
  Route r({{50.0, -10.0}, {50.01, -10.0}}, true);
  const auto home = r.pose_at(r.length_m() * 3);
  EXPECT_NEAR(home.position.lat_deg, 50.0, 1e-9);
  EXPECT_FALSE(home.finished);
  const auto back = r.pose_at(r.length_m() * 0.75);
  EXPECT_NEAR(back.heading_deg, 180.0, 1e-6);
}

TEST(LocalFrame, RoundTrip) {
  LocalFrame f({50.1, -10.1});
  const auto p = f.to_geo({1234.5, -678.9});
  const auto en = f.to_local(p);
  EXPECT_NEAR(en.east_m, 1234.5, 1e-3);
  EXPECT_NEAR(en.north_m, -678.9, 1e-3);
}
