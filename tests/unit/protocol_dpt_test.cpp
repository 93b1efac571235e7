#include <gtest/gtest.h>

#include <random>

#include "protocol/nmea/dpt.hpp"

using namespace echotwin::protocol;

namespace {
Result<Dpt> parse(const std::string& line) {
  auto s = parse_sentence(line);
  if (!s) return s.error();
  return parse_dpt(*s);
}
}  // namespace

TEST(Dpt, RealThreeFieldWithEmptyRange) {
  auto d = parse("$SDDPT,5.3,0.4,*79");  // bundg_zeus_9.log
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(*d->depth_below_transducer_m, 5.3);
  EXPECT_DOUBLE_EQ(*d->offset_m, 0.4);
  EXPECT_FALSE(d->range_m);
}

TEST(Dpt, RealTwoFieldForm) {
  auto d = parse("$INDPT,2.2,0.0*47");  // humminbird-M37.log
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->talker, "IN");
  EXPECT_DOUBLE_EQ(*d->depth_below_transducer_m, 2.2);
}

TEST(Dpt, NegativeOffsetIsTransducerToKeel) {
  auto d = parse("$SDDPT,12.3,-0.6*4C");
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(*d->offset_m, -0.6);
}

TEST(Dpt, FormatMatchesReferenceExample) {
  Dpt d;
  d.depth_below_transducer_m = 12.3;
  d.offset_m = -0.6;
  d.range_m = 50;
  EXPECT_EQ(format_dpt(d), frame_sentence("SDDPT,12.30,-0.60,50"));
}

TEST(Dpt, NoDepthIsAnEmptyField) {
  Dpt d;
  d.offset_m = -0.7;
  d.range_m = 20;
  const std::string s = format_dpt(d);
  EXPECT_EQ(s.substr(0, 14), "$SDDPT,,-0.70,");
  auto back = parse(s);
  ASSERT_TRUE(back.ok());
  EXPECT_FALSE(back->depth_below_transducer_m);
}

TEST(Dpt, NegativeDepthIsAnError) { EXPECT_EQ(parse(frame_sentence("SDDPT,-1.0,0.5")).error(), ParseError::bad_field); }

TEST(Dpt, RoundTripProperty) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> depth(0.0, 6000.0), off(-10.0, 10.0);
  for (int i = 0; i < 5000; ++i) {
    Dpt d;
    d.depth_below_transducer_m = std::round(depth(rng) * 100) / 100;
    d.offset_m = std::round(off(rng) * 100) / 100;
    d.range_m = 200;
    const std::string s = format_dpt(d);
    ASSERT_LE(s.size(), max_sentence_chars);
    auto back = parse(s);
    ASSERT_TRUE(back.ok()) << s;
    EXPECT_NEAR(*back->depth_below_transducer_m, *d.depth_below_transducer_m, 1e-9);
    EXPECT_NEAR(*back->offset_m, *d.offset_m, 1e-9);
    EXPECT_EQ(back->range_m, d.range_m);
  }
}
