// THS, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/ths.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Ths, RealCapture) {
  auto t = parse_with(parse_ths, "$GNTHS,244.28,A*11");  // skytraq-PX1172RH_DS.log
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(*t->heading_deg, 244.28);
  EXPECT_TRUE(t->valid());
}

TEST(Ths, ModeVIsNotValidAndUnknownModeIsAnError) {
  EXPECT_FALSE(parse_with(parse_ths, frame_sentence("HETHS,10.0,V"))->valid());
  EXPECT_EQ(parse_with(parse_ths, frame_sentence("HETHS,10.0,X")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_ths, frame_sentence("HETHS,10.0")).error(), ParseError::missing_field);
}

TEST(Ths, RoundTrip) {
  for (char m : {'A', 'E', 'M', 'S', 'V'}) {
    Ths t;
    t.heading_deg = 359.99;
    t.mode = m;
    auto back = parse_with(parse_ths, format_ths(t));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, t);
  }
}
