// VHW, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/vhw.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Vhw, RealCapture) {
  auto v = parse_with(parse_vhw, "$SDVHW,231.3,T,229.9,M,6.6,N,12.3,K*71");  // bundg_zeus_9.log
  ASSERT_TRUE(v.ok());
  EXPECT_DOUBLE_EQ(*v->heading_true_deg, 231.3);
  EXPECT_DOUBLE_EQ(*v->stw_kn, 6.6);
  EXPECT_DOUBLE_EQ(*v->stw_kmh, 12.3);
}

TEST(Vhw, EmptyHeadingsAreAbsent) {
  auto v = parse_with(parse_vhw, frame_sentence("VWVHW,,T,,M,4.2,N,7.8,K"));
  ASSERT_TRUE(v.ok());
  EXPECT_FALSE(v->heading_true_deg);
  EXPECT_EQ(parse_with(parse_vhw, frame_sentence("VWVHW,,T,,M,-4.2,N,7.8,K")).error(), ParseError::bad_field);
}

TEST(Vhw, RoundTrip) {
  Vhw v;
  v.heading_true_deg = 1.5;
  v.stw_kn = 3.2;
  EXPECT_EQ(*parse_with(parse_vhw, format_vhw(v)), v);
}
