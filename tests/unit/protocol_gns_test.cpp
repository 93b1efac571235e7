// GNS, with the examples of Trimble's OEM receiver help (NMEA-0183messages_GNS).
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/gns.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Gns, TrimbleExampleRtk) {
  auto g = parse_with(parse_gns, "$GNGNS,014035.00,4332.69262,S,17235.48549,E,RR,13,0.9,25.63,11.24,,*70");
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(g->position->lat_deg, -(43 + 32.69262 / 60), 1e-12);
  EXPECT_NEAR(g->position->lon_deg, 172 + 35.48549 / 60, 1e-12);
  EXPECT_EQ(g->mode, "RR");
  EXPECT_TRUE(g->valid());
  EXPECT_EQ(g->satellites, 13);
  EXPECT_DOUBLE_EQ(*g->altitude_m, 25.63);
}

TEST(Gns, PerConstellationLineWithoutPosition) {
  auto g = parse_with(parse_gns, "$GPGNS,014035.00,,,,,,8,,,,1.0,23*76");
  ASSERT_TRUE(g.ok());
  EXPECT_FALSE(g->position);
  EXPECT_FALSE(g->valid());  // empty mode: no fix
}

TEST(Gns, AllNModeIsNoFix) {
  auto g = parse_with(parse_gns, frame_sentence("GNGNS,112257.00,3844.24011,N,00908.43828,W,NN,03,10.5,,"));
  ASSERT_TRUE(g.ok());
  EXPECT_FALSE(g->valid());
  EXPECT_EQ(parse_with(parse_gns, frame_sentence("GNGNS,112257.00,3844.24011,N,00908.43828,W,a1,03,10.5,,")).error(),
            ParseError::bad_field);
}

TEST(Gns, RoundTrip) {
  Gns g;
  g.utc_time_of_day_s = 3600.25;
  g.position = echotwin::core::GeoPoint{54.5, 10.125};
  g.mode = "AA";
  g.satellites = 7;
  g.hdop = 1.2;
  g.altitude_m = 3.4;
  g.geoid_separation_m = 40.1;
  auto back = parse_with(parse_gns, format_gns(g));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, g);
}
