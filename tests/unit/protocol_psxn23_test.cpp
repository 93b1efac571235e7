// PSXN,23 (Seapath), with the sample documented in Debian's pynmea2 (types/proprietary/sxn.py).
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/psxn23.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Psxn23, DocumentedSample) {
  auto p = parse_with(parse_psxn23, "$PSXN,23,0.30,-0.97,298.57,0.13*1B");
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(*p->roll_deg, 0.30);
  EXPECT_DOUBLE_EQ(*p->pitch_deg, -0.97);
  EXPECT_DOUBLE_EQ(*p->heading_deg, 298.57);
  EXPECT_DOUBLE_EQ(*p->heave_down_m, 0.13);
}

TEST(Psxn23, OtherMessageIdsAreNotThisSentence) {
  EXPECT_EQ(parse_with(parse_psxn23, frame_sentence("PSXN,20,0,0,0,0")).error(), ParseError::unknown_sentence);
  EXPECT_EQ(parse_with(parse_psxn23, frame_sentence("PSXN,23,0.3,-0.9")).error(), ParseError::missing_field);
  EXPECT_EQ(parse_with(parse_psxn23, frame_sentence("PSXN,23,0.3,-91,10,0")).error(), ParseError::bad_field);
}

TEST(Psxn23, RoundTrip) {
  Psxn23 p{-4.25, 1.5, 12.0, -0.75};
  EXPECT_EQ(*parse_with(parse_psxn23, format_psxn23(p)), p);
}
