// XDR, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/xdr.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Xdr, RealPypilotRollAndPitch) {
  auto r = parse_with(parse_xdr, "$APXDR,A,3.861,D,ROLL*65");  // pypilot.log
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->count, 1u);
  EXPECT_EQ(xdr_attitude(r->measurements[0]), XdrAttitude::roll);
  EXPECT_DOUBLE_EQ(*r->measurements[0].value, 3.861);
  auto p = parse_with(parse_xdr, "$APXDR,A,0.135,D,PTCH*7C");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(xdr_attitude(p->measurements[0]), XdrAttitude::pitch);
}

TEST(Xdr, RealZeusMixedQuadrupletsSkipOtherTypes) {
  auto x = parse_with(parse_xdr, "$IIXDR,C,,C,AIRTEMP,A,-1.0,D,HEEL,A,2.9,D,TRIM,P,,B,BARO,A,-3.9,D,RUDDER*29");
  ASSERT_TRUE(x.ok());
  ASSERT_EQ(x->count, 5u);
  EXPECT_EQ(xdr_attitude(x->measurements[0]), XdrAttitude::none);  // temperature
  EXPECT_FALSE(x->measurements[0].value);                          // empty, not 0
  EXPECT_EQ(xdr_attitude(x->measurements[1]), XdrAttitude::roll);   // HEEL
  EXPECT_DOUBLE_EQ(*x->measurements[1].value, -1.0);
  EXPECT_EQ(xdr_attitude(x->measurements[2]), XdrAttitude::pitch);  // TRIM
  EXPECT_EQ(xdr_attitude(x->measurements[4]), XdrAttitude::none);   // RUDDER is an angle, not attitude
}

TEST(Xdr, RealTntPitchRollAndMagnetometer) {
  auto x = parse_with(parse_xdr, "$HCXDR,A,171,D,PITCH,A,-37,D,ROLL,G,367,,MAGX,G,2420,,MAGY,G,-8984,,MAGZ*41");
  ASSERT_TRUE(x.ok());
  ASSERT_EQ(x->count, 5u);
  EXPECT_DOUBLE_EQ(*x->measurements[0].value, 171.0);
  EXPECT_DOUBLE_EQ(*x->measurements[1].value, -37.0);
  EXPECT_EQ(x->measurements[2].unit, "");
}

TEST(Xdr, BrokenQuadrupletsAreErrors) {
  EXPECT_EQ(parse_with(parse_xdr, frame_sentence("IIXDR,A,1.0,D")).error(), ParseError::missing_field);
  EXPECT_EQ(parse_with(parse_xdr, frame_sentence("IIXDR,A,1.0,D,ROLL,A")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_xdr, frame_sentence("IIXDR,AB,1.0,D,ROLL")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_xdr, frame_sentence("IIXDR,A,999,D,ROLL")).error(), ParseError::bad_field);
}

TEST(Xdr, RoundTrip) {
  Xdr x;
  x.measurements[0] = {'A', 2.5, "D", "ROLL"};
  x.measurements[1] = {'A', -1.25, "D", "PITCH"};
  x.measurements[2] = {'C', std::nullopt, "C", "AIRTEMP"};
  x.count = 3;
  EXPECT_EQ(*parse_with(parse_xdr, format_xdr(x)), x);
}
