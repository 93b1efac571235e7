// HRM. The only example we have (reference/nmea-interfaces.md §2.2, from a third-party parser)
// has no checksum; it is framed here. The layout is not checked against IEC 61162-1 Ed. 5.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/hrm.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Hrm, ThirdPartyExample) {
  auto h = parse_with(parse_hrm, frame_sentence("HEHRM,12.5,5.2,15.3,13.7,A,16.8,15.1,121519,23,03"));
  ASSERT_TRUE(h.ok());
  EXPECT_DOUBLE_EQ(*h->heel_deg, 12.5);
  EXPECT_DOUBLE_EQ(*h->roll_period_s, 5.2);
  EXPECT_TRUE(h->valid);
  EXPECT_DOUBLE_EQ(*h->reset_time_of_day_s, 12 * 3600 + 15 * 60 + 19);
  EXPECT_EQ(h->reset_month, 3);
}

TEST(Hrm, BadDayOrStatus) {
  EXPECT_EQ(parse_with(parse_hrm, frame_sentence("HEHRM,12.5,5.2,15.3,13.7,A,16.8,15.1,121519,32,03")).error(),
            ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_hrm, frame_sentence("HEHRM,12.5,5.2,15.3,13.7,X")).error(), ParseError::bad_field);
}

TEST(Hrm, RoundTrip) {
  Hrm h;
  h.heel_deg = -3.5;
  h.roll_period_s = 8.0;
  h.valid = true;
  h.reset_time_of_day_s = 60.0;
  h.reset_day = 1;
  h.reset_month = 12;
  EXPECT_EQ(*parse_with(parse_hrm, format_hrm(h)), h);
}
