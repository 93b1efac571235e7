// PASHR, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/pashr.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Pashr, RealOxtsCapture) {
  auto p = parse_with(parse_pashr, "$PASHR,204132.000,010.51,T,+00.39,-00.79,-00.84,0.151,0.075,0.555,1,0*03");  // rst39.log
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(*p->utc_time_of_day_s, 20 * 3600 + 41 * 60 + 32);
  EXPECT_DOUBLE_EQ(*p->heading_deg, 10.51);
  EXPECT_DOUBLE_EQ(*p->roll_deg, 0.39);
  EXPECT_DOUBLE_EQ(*p->pitch_deg, -0.79);
  EXPECT_DOUBLE_EQ(*p->heave_m, -0.84);
  EXPECT_EQ(p->aiding_status, 1);
}

TEST(Pashr, AshtechWordFormsAreOtherSentences) {
  // ac12_binary.log style: $PASHR,POS,... has another layout; it must not be misread as attitude.
  EXPECT_EQ(parse_with(parse_pashr, frame_sentence("PASHR,POS,0,05,001707.00,3722.3691,N")).error(),
            ParseError::unknown_sentence);
  EXPECT_EQ(parse_with(parse_pashr, frame_sentence("PASHR,204132.000,010.51,X,+00.39,-00.79,-00.84")).error(),
            ParseError::bad_field);
}

TEST(Pashr, RoundTrip) {
  Pashr p;
  p.utc_time_of_day_s = 3600.5;
  p.heading_deg = 359.5;
  p.roll_deg = -2.25;
  p.pitch_deg = 1.0;
  p.heave_m = 0.5;
  p.roll_sd_deg = 0.151;
  p.aiding_status = 2;
  p.imu_status = 0;
  EXPECT_EQ(*parse_with(parse_pashr, format_pashr(p)), p);
}
