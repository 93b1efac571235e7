#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/dtm.hpp"

using namespace echotwin::protocol;
using echotwin::protocol::test::parse_with;

TEST(Dtm, BridgeCommandSaysWgs84) {
  // Bridge Command's DTM (bridgecommand/bc src/NMEA.cpp): the local datum only.
  auto d = parse_with(parse_dtm, frame_sentence("RADTM,W84,,,,,,,"));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->talker, "RA");
  EXPECT_EQ(d->local_datum, "W84");
  EXPECT_TRUE(d->reference_datum.empty());
  EXPECT_FALSE(d->lat_offset_min);
  EXPECT_TRUE(d->wgs84());
  EXPECT_TRUE(datum_warning(*d).empty());
}

TEST(Dtm, ALocalDatumWithOffsets) {
  auto d = parse_with(parse_dtm, frame_sentence("GPDTM,999,A,0.08,S,0.15,W,-2.5,W84"));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->local_datum, "999");
  EXPECT_EQ(d->subdivision, "A");
  EXPECT_DOUBLE_EQ(*d->lat_offset_min, -0.08);
  EXPECT_DOUBLE_EQ(*d->lon_offset_min, -0.15);
  EXPECT_DOUBLE_EQ(*d->altitude_offset_m, -2.5);
  EXPECT_EQ(d->reference_datum, "W84");
  EXPECT_FALSE(d->wgs84());
  EXPECT_NE(datum_warning(*d).find("datum 999 (reference W84), not WGS 84"), std::string::npos);
  auto w72 = parse_with(parse_dtm, frame_sentence("GPDTM,W72,,0.0,N,0.0,E,0.0,W84"));
  ASSERT_TRUE(w72.ok());
  EXPECT_FALSE(w72->wgs84());
}

TEST(Dtm, BadFieldsAreErrors) {
  EXPECT_EQ(parse_with(parse_dtm, frame_sentence("GPDTM,W84,,0.1,X,,,,W84")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_dtm, frame_sentence("GPDTM,w84,,,,,,,")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_dtm, frame_sentence("GPDTM,W84,AB,,,,,,")).error(), ParseError::bad_field);
  EXPECT_EQ(parse_with(parse_dtm, frame_sentence("GPDTM,W84,,,,,,1e400,W84")).error(), ParseError::bad_field);
}
