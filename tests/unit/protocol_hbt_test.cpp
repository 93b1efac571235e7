// HBT (output): parse(format(x)) == x.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/hbt.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Hbt, FormatsAndRoundTrips) {
  Hbt h;
  h.interval_s = 50.0;  // FE-800: every 50 s
  h.sequence = 7;
  EXPECT_EQ(format_hbt(h), frame_sentence("SDHBT,50.0,A,7"));
  for (int seq = 0; seq < 10; ++seq) {
    h.sequence = seq;
    h.normal = seq % 2 == 0;
    EXPECT_EQ(*parse_with(parse_hbt, format_hbt(h)), h);
  }
}

TEST(Hbt, SequenceOutOfRange) {
  EXPECT_EQ(parse_with(parse_hbt, frame_sentence("SDHBT,50.0,A,10")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_hbt, frame_sentence("SDHBT,50.0,A")).error(), ParseError::missing_field);
}
