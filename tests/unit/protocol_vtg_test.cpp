// VTG in both forms, with real captures from gpsd's test logs.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/vtg.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(Vtg, RealCaptureNewForm) {
  auto v = parse_with(parse_vtg, "$GPVTG,230.5,T,229.1,M,5.6,N,10.4,K,A*19");  // bundg_zeus_9.log
  ASSERT_TRUE(v.ok());
  EXPECT_DOUBLE_EQ(*v->cog_true_deg, 230.5);
  EXPECT_DOUBLE_EQ(*v->sog_kn, 5.6);
  EXPECT_EQ(v->mode, 'A');
  EXPECT_FALSE(v->old_form);
}

TEST(Vtg, RealCaptureWithoutMode) {
  auto v = parse_with(parse_vtg, "$INVTG,77.5,T,93.3,M,5.2,N,9.7,K*5B");  // humminbird-M37.log
  ASSERT_TRUE(v.ok());
  EXPECT_DOUBLE_EQ(*v->cog_magnetic_deg, 93.3);
  EXPECT_FALSE(v->mode);
  EXPECT_TRUE(v->valid());
}

TEST(Vtg, OldLetterlessForm) {
  auto v = parse_with(parse_vtg, frame_sentence("GPVTG,054.7,034.4,005.5,010.2"));
  ASSERT_TRUE(v.ok());
  EXPECT_TRUE(v->old_form);
  EXPECT_DOUBLE_EQ(*v->cog_true_deg, 54.7);
  EXPECT_DOUBLE_EQ(*v->sog_kn, 5.5);
}

TEST(Vtg, KmhOnlyGivesKnots) {
  auto v = parse_with(parse_vtg, frame_sentence("GPVTG,10.0,T,,M,,N,18.52,K,A"));
  ASSERT_TRUE(v.ok());
  EXPECT_NEAR(*v->speed_kn(), 10.0, 1e-12);
}

TEST(Vtg, ModeNAndBadUnits) {
  EXPECT_FALSE(parse_with(parse_vtg, frame_sentence("GPVTG,,T,,M,0.0,N,0.0,K,N"))->valid());
  EXPECT_EQ(parse_with(parse_vtg, frame_sentence("GPVTG,10,T,9,M,5,X,9,K,A")).error(), ParseError::bad_field);
}

TEST(Vtg, RoundTripBothForms) {
  Vtg v;
  v.cog_true_deg = 12.3;
  v.cog_magnetic_deg = 10.1;
  v.sog_kn = 6.5;
  v.sog_kmh = 12.0;
  v.mode = 'D';
  EXPECT_EQ(*parse_with(parse_vtg, format_vtg(v)), v);
  v.mode.reset();
  v.old_form = true;
  EXPECT_EQ(*parse_with(parse_vtg, format_vtg(v)), v);
}
