#include <gtest/gtest.h>

#include "protocol/nmea/hdt.hpp"

using namespace echotwin::protocol;

namespace {
Result<Hdt> parse(const std::string& line) {
  auto s = parse_sentence(line);
  if (!s) return s.error();
  return parse_hdt(*s);
}
}  // namespace

TEST(Hdt, RealCaptures) {
  auto h = parse("$GPHDT,274.07,T*03");  // skytraq-PX1172RH_DS.log
  ASSERT_TRUE(h.ok());
  EXPECT_DOUBLE_EQ(*h->heading_deg, 274.07);
  auto empty = parse("$GPHDT,,T*1B");  // hemi.log: no heading yet
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(empty->heading_deg);
}

TEST(Hdt, BridgeCommandGyroTalker) {
  auto h = parse(frame_sentence("HEHDT,45.3,T"));
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->talker, "HE");
  EXPECT_DOUBLE_EQ(*h->heading_deg, 45.3);
}

TEST(Hdt, OutOfRangeOrWrongUnitIsAnError) {
  EXPECT_EQ(parse(frame_sentence("HEHDT,361.0,T")).error(), ParseError::bad_field);
  EXPECT_EQ(parse(frame_sentence("HEHDT,-1.0,T")).error(), ParseError::bad_field);
  EXPECT_EQ(parse(frame_sentence("HEHDT,10.0,M")).error(), ParseError::bad_field);
  EXPECT_EQ(parse(frame_sentence("HEHDT,ten,T")).error(), ParseError::bad_field);
}

TEST(Hdt, FormatRoundTrip) {
  for (double hd : {0.0, 0.1, 123.4, 359.9}) {
    Hdt h;
    h.heading_deg = hd;
    auto back = parse(format_hdt(h));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, h);
  }
}
