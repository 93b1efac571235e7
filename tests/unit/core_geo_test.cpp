#include <gtest/gtest.h>

#include "core/geo/local_frame.hpp"

using namespace echotwin::core;

TEST(TransducerPosition, MatchesTheGeographicLibReferenceCase) {
  // ../shared/reference/charts-scale-style.md §1.5, computed there with GeographicLib
  // LocalCartesian: reference point 50 N 10 W, arm 30 m fwd, 2 m stbd, 3 m down, heading 45,
  // roll 10 -> 50.0001815 -9.9996898, h = -3.30 m.
  const auto t = transducer_position({50.0, -10.0}, 45.0, {30.0, 2.0, 3.0}, 10.0, 0.0);
  EXPECT_NEAR(t.point.lat_deg, 50.0001815, 5e-8);
  EXPECT_NEAR(t.point.lon_deg, -9.9996898, 5e-8);
  EXPECT_NEAR(t.up_m, -3.30, 0.005);
}

TEST(TransducerPosition, HeadingTurnsTheArm) {
  const LeverArm fwd{100.0, 0.0, 0.0};
  for (double hdg : {0.0, 90.0, 180.0, 270.0, 33.0}) {
    const GeoPoint ref{50.0, -10.0};
    const auto t = transducer_position(ref, hdg, fwd);
    const auto leg = geodesic_inverse(ref, t.point);
    EXPECT_NEAR(leg.distance_m, 100.0, 0.01) << hdg;
    EXPECT_NEAR(leg.azimuth_deg, hdg, 0.01) << hdg;
  }
  // A starboard arm on heading 0 points east; pitch bow-up lifts a forward arm.
  EXPECT_NEAR(geodesic_inverse({50, -10}, transducer_position({50, -10}, 0.0, {0, 10, 0}).point).azimuth_deg, 90.0, 0.01);
  EXPECT_NEAR(transducer_position({50, -10}, 0.0, {10, 0, 0}, 0.0, 30.0).up_m, 5.0, 0.001);
}

TEST(MetresPerDegree, AgreesWithGeodesicsOnWGS84) {
  // Against GeographicLib geodesics over 0.001 degree (short enough that the radius is constant).
  for (double lat : {0.0, 30.0, 50.0, 70.0, 89.9}) {
    const auto m = metres_per_degree(lat);
    EXPECT_NEAR(m.lat_m * 0.001, geodesic_inverse({lat - 0.0005, 0}, {lat + 0.0005, 0}).distance_m, 1e-4) << lat;
    EXPECT_NEAR(m.lon_m * 0.001, geodesic_inverse({lat, -0.0005}, {lat, 0.0005}).distance_m, 1e-4) << lat;
  }
  // a * pi / 180 of longitude at the equator (WGS 84 a = 6 378 137 m).
  EXPECT_NEAR(metres_per_degree(0.0).lon_m, 111319.490793, 1e-6);
}
