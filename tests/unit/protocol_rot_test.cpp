// ROT, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/rot.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Rot, RealCaptures) {
  auto r = parse_with(parse_rot, "$HEROT,0.0,A*2B");  // saab-r4.log
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(*r->rate_deg_per_min, 0.0);
  EXPECT_TRUE(r->valid);
  auto p = parse_with(parse_rot, "$APROT,0.013,A*35");  // pypilot.log
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(*p->rate_deg_per_min, 0.013);
}

TEST(Rot, NegativeIsToPortAndVoidIsKept) {
  auto r = parse_with(parse_rot, frame_sentence("TIROT,-12.5,V"));
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(*r->rate_deg_per_min, -12.5);
  EXPECT_FALSE(r->valid);
  EXPECT_EQ(parse_with(parse_rot, frame_sentence("TIROT,1e9,A")).error(), ParseError::bad_field);
}

TEST(Rot, RoundTrip) {
  Rot r;
  r.rate_deg_per_min = -3.4;
  EXPECT_EQ(*parse_with(parse_rot, format_rot(r)), r);
}
