// NMEA 4 TAG blocks. Checksums computed here (reference/nmea-interfaces.md §2.3 warns that
// published examples carry wrong ones).
#include <gtest/gtest.h>

#include "protocol/nmea/sentence.hpp"
#include "protocol/nmea/tag_block.hpp"

using namespace echotwin::protocol;

TEST(TagBlock, ReferenceExample) {
  auto t = parse_tag_block("s:SD0001,n:1,c:1704110400*65");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->source, "SD0001");
  EXPECT_EQ(t->line_count, 1);
  EXPECT_DOUBLE_EQ(*t->unix_time_s, 1704110400.0);
}

TEST(TagBlock, MillisecondsAsSignalKWrites) {
  // 13 digits: Date.now() in the Signal K -450 plugin; lower-case one-digit hex as toString(16).
  const std::string body = "s:SK0001,c:1704110400123";
  const auto cs = nmea_checksum(body);
  char hex[4];
  std::snprintf(hex, sizeof hex, "%x", cs);
  auto t = parse_tag_block(body + "*" + hex);
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(*t->unix_time_s, 1704110400.123);
}

TEST(TagBlock, PublishedExampleWithWrongChecksumIsRefused) {
  // NemaStudio's blog prints *20 for a block whose XOR is 0x7C.
  EXPECT_EQ(parse_tag_block("s:HE0002,c:1474107266,n:5*20").error(), ParseError::bad_tag_checksum);
  EXPECT_TRUE(parse_tag_block("s:HE0002,c:1474107266,n:5*7C").ok());
}

TEST(TagBlock, MalformedBlocks) {
  EXPECT_EQ(parse_tag_block("s:SD0001").error(), ParseError::bad_tag_block);       // no checksum
  EXPECT_EQ(parse_tag_block("s:SD0001*6").error(), ParseError::bad_tag_checksum);  // one digit, wrong
  EXPECT_EQ(parse_tag_block("x:1*" + std::string("4B")).error(), ParseError::bad_tag_checksum);
  const std::string unknown_code = "x:1";
  char hex[4];
  std::snprintf(hex, sizeof hex, "%02X", nmea_checksum(unknown_code));
  EXPECT_EQ(parse_tag_block(unknown_code + "*" + hex).error(), ParseError::bad_tag_block);
  const std::string bad_time = "c:12a";
  std::snprintf(hex, sizeof hex, "%02X", nmea_checksum(bad_time));
  EXPECT_EQ(parse_tag_block(bad_time + "*" + hex).error(), ParseError::bad_tag_block);
}

TEST(TagBlock, RoundTrip) {
  TagBlock t;
  t.source = "GP0003";
  t.destination = "SD0001";
  t.group = "1-2-42";
  t.line_count = 999;
  t.relative_time = 17;
  t.unix_time_s = 1700000000.0;
  t.text = "hello";
  const std::string f = format_tag_block(t);
  ASSERT_EQ(f.front(), '\\');
  ASSERT_EQ(f.back(), '\\');
  auto back = parse_tag_block(std::string_view(f).substr(1, f.size() - 2));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, t);
}
