// ZDA, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/zda.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Zda, RealCaptureWithZone) {
  auto z = parse_with(parse_zda, "$GPZDA,094737,20,08,2018,-01,00*6B");  // bundg_zeus_9.log
  ASSERT_TRUE(z.ok());
  EXPECT_EQ(z->date, (CalendarDate{2018, 8, 20}));
  EXPECT_EQ(z->zone_hours, -1);
  // 2018-08-20T09:47:37Z
  EXPECT_DOUBLE_EQ(*z->utc_epoch_s(), 1534758457.0);
}

TEST(Zda, RealCaptureWithoutZone) {
  auto z = parse_with(parse_zda, "$GPZDA,204133.000,19,02,2014,,*5C");  // rst39.log
  ASSERT_TRUE(z.ok());
  EXPECT_FALSE(z->zone_hours);
  EXPECT_DOUBLE_EQ(*z->utc_time_of_day_s, 20 * 3600 + 41 * 60 + 33);
}

TEST(Zda, PartialOrImpossibleDateIsAnError) {
  EXPECT_EQ(parse_with(parse_zda, frame_sentence("GPZDA,094737,20,,2018,,")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_zda, frame_sentence("GPZDA,094737,20,13,2018,,")).error(), ParseError::bad_field);
}

TEST(Zda, RoundTrip) {
  Zda z;
  z.utc_time_of_day_s = 86399.5;
  z.date = CalendarDate{2024, 2, 29};
  z.zone_hours = -1;
  z.zone_minutes = 0;
  EXPECT_EQ(*parse_with(parse_zda, format_zda(z)), z);
  z.zone_hours = 2;
  EXPECT_EQ(*parse_with(parse_zda, format_zda(z)), z);
}
