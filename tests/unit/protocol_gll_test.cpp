// GLL, with real captures from gpsd's test logs (tests/data/nmea/gpsd-logs, BSD-2-Clause).
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/gll.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Gll, RealCaptureWithMode) {
  auto g = parse_with(parse_gll, "$GPGLL,5251.0093,N,00518.8170,E,094736,A,A*43");  // bundg_zeus_9.log
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(g->position->lat_deg, 52 + 51.0093 / 60, 1e-12);
  EXPECT_NEAR(g->position->lon_deg, 5 + 18.8170 / 60, 1e-12);
  EXPECT_DOUBLE_EQ(*g->utc_time_of_day_s, 9 * 3600 + 47 * 60 + 36);
  EXPECT_TRUE(g->valid);
  EXPECT_EQ(g->mode, 'A');
}

TEST(Gll, RealCaptureThreeDecimalMinutes) {
  auto g = parse_with(parse_gll, "$ECGLL,5119.881,N,00125.169,E,164326,A,D*52");  // sounder.log
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->talker, "EC");
  EXPECT_NEAR(g->position->lat_deg, 51.331350, 1e-6);  // gpsd sounder.log.chk: 51.331350000
  EXPECT_EQ(g->mode, 'D');
}

TEST(Gll, VoidStatusOrModeNIsNotValid) {
  EXPECT_FALSE(parse_with(parse_gll, frame_sentence("GPGLL,5251.0093,N,00518.8170,E,094736,V,A"))->valid);
  EXPECT_FALSE(parse_with(parse_gll, frame_sentence("GPGLL,5251.0093,N,00518.8170,E,094736,A,N"))->valid);
  EXPECT_EQ(parse_with(parse_gll, frame_sentence("GPGLL,5251.0093,X,00518.8170,E,094736,A,A")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_gll, frame_sentence("GPGLL,5251.0093,N")).error(), ParseError::missing_field);
}

TEST(Gll, RoundTrip) {
  Gll g;
  g.position = echotwin::core::GeoPoint{-33.5, -70.25};
  g.utc_time_of_day_s = 45296.5;
  g.valid = true;
  g.mode = 'S';
  auto back = parse_with(parse_gll, format_gll(g));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, g);
}
