// ALR (output): parse(format(x)) == x and the 82-character limit.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/alr.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Alr, FormatsTheFe800Layout) {
  Alr a;
  a.utc_time_of_day_s = 12 * 3600 + 30 * 60;
  a.alarm_id = 1;
  a.active = true;
  a.text = "SHALLOW DEPTH";
  EXPECT_EQ(format_alr(a), frame_sentence("SDALR,123000.00,001,A,V,SHALLOW DEPTH"));
}

TEST(Alr, RoundTripAndReservedCharacters) {
  Alr a;
  a.utc_time_of_day_s = 5.25;
  a.alarm_id = 999;
  a.acknowledged = true;
  a.text = "NO POSITION INPUT";
  EXPECT_EQ(*parse_with(parse_alr, format_alr(a)), a);
  a.text = "A*B,C$D";
  EXPECT_EQ(parse_with(parse_alr, format_alr(a))->text, "A B C D");
}

TEST(Alr, LongTextStaysWithin82Characters) {
  Alr a;
  a.text = std::string(200, 'X');
  const auto s = format_alr(a);
  EXPECT_LE(s.size(), max_sentence_chars);
  EXPECT_TRUE(parse_sentence(s).ok());
}

TEST(Alr, BadFields) {
  EXPECT_EQ(parse_with(parse_alr, frame_sentence("SDALR,123000.00,1000,A,V,X")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_alr, frame_sentence("SDALR,123000.00,001,B,V,X")).error(), ParseError::bad_field);
}
