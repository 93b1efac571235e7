// HDG, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/hdg.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Hdg, RealCaptureWithVariationOnly) {
  auto h = parse_with(parse_hdg, "$SDHDG,229.8,,,1.3,E*36");  // bundg_zeus_9.log
  ASSERT_TRUE(h.ok());
  EXPECT_DOUBLE_EQ(*h->magnetic_heading_deg, 229.8);
  EXPECT_FALSE(h->deviation_deg);
  EXPECT_DOUBLE_EQ(*h->variation_deg, 1.3);
  EXPECT_NEAR(*h->true_heading_deg(), 231.1, 1e-9);
}

TEST(Hdg, DeviationAndWestVariationWrap) {
  auto h = parse_with(parse_hdg, frame_sentence("HCHDG,2.0,1.5,E,4.0,W"));
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(*h->true_heading_deg(), 359.5, 1e-9);
}

TEST(Hdg, NoVariationMeansNoTrueHeading) {
  auto h = parse_with(parse_hdg, frame_sentence("HCHDG,98.3,,,,"));
  ASSERT_TRUE(h.ok());
  EXPECT_FALSE(h->true_heading_deg());
}

TEST(Hdg, ValueWithoutLetterIsAnError) {
  EXPECT_EQ(parse_with(parse_hdg, frame_sentence("HCHDG,98.3,,,1.3,")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_hdg, frame_sentence("HCHDG,98.3,,,1.3,N")).error(), ParseError::bad_field);
}

TEST(Hdg, RoundTrip) {
  Hdg h;
  h.magnetic_heading_deg = 123.4;
  h.deviation_deg = -2.5;
  h.variation_deg = 3.1;
  auto back = parse_with(parse_hdg, format_hdg(h));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, h);
}
