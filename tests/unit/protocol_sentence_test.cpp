// Framing and checksum (IEC 61162-1), with real captured strings from gpsd's test logs
// (tests/data/nmea/gpsd-logs, BSD-2-Clause, see COPYING there).

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "protocol/nmea/sentence.hpp"

using namespace echotwin::protocol;

TEST(Sentence, FramesRealGga) {
  auto r = parse_sentence("$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4B\r\n");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->start, '$');
  EXPECT_EQ(r->talker, "GP");
  EXPECT_EQ(r->formatter, "GGA");
  EXPECT_EQ(r->field_count, 14u);
  EXPECT_EQ(r->field(0), "094736");
  EXPECT_EQ(r->field(13), "");
  EXPECT_TRUE(r->had_checksum);
}

TEST(Sentence, ChecksumIsXorOfBody) {
  // Worked examples from reference/nmea-interfaces.md §1.1.
  EXPECT_EQ(frame_sentence("SDDPT,12.3,0.5,100.0"), "$SDDPT,12.3,0.5,100.0*61\r\n");
  EXPECT_EQ(frame_sentence("SDDBT,40.4,f,12.3,M,6.7,F"), "$SDDBT,40.4,f,12.3,M,6.7,F*07\r\n");
  // The reference prints this one as *45; the XOR of its body is 0x4C (checked by hand).
  EXPECT_EQ(frame_sentence("SDDPT,12.3,-0.6"), "$SDDPT,12.3,-0.6*4C\r\n");
}

TEST(Sentence, AcceptsLowerCaseChecksumAndBareLf) {
  EXPECT_TRUE(parse_sentence("$SDDBT,40.4,f,12.3,M,6.7,F*07\n").ok());
  EXPECT_TRUE(parse_sentence("$GPHDT,274.07,T*03").ok());
  auto lower = parse_sentence("$SDDPT,5.3,0.4,*79");
  ASSERT_TRUE(lower.ok());
  // 0x7E written lower-case
  EXPECT_TRUE(parse_sentence("$SDDPT,5.4,0.4,*7e").ok());
}

TEST(Sentence, RejectsBadChecksum) {
  auto r = parse_sentence("$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4C");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), ParseError::bad_checksum);
}

TEST(Sentence, MissingChecksumOnlyWhenAllowed) {
  EXPECT_EQ(parse_sentence("$GPHDT,274.07,T").error(), ParseError::missing_checksum);
  EXPECT_TRUE(parse_sentence("$GPHDT,274.07,T", FrameOptions{true}).ok());
}

TEST(Sentence, RejectsOverlongAndBadFraming) {
  std::string body = "GPTXT," + std::string(80, 'A');
  EXPECT_EQ(parse_sentence(frame_sentence(body)).error(), ParseError::too_long);
  EXPECT_EQ(parse_sentence("").error(), ParseError::empty);
  EXPECT_EQ(parse_sentence("   \r\n").error(), ParseError::empty);
  EXPECT_EQ(parse_sentence("GPHDT,274.07,T*03").error(), ParseError::bad_framing);
  EXPECT_EQ(parse_sentence("$GPHDT,274.07,T*0").error(), ParseError::bad_framing);
  EXPECT_EQ(parse_sentence("$GPHDT,274.07,T*0G").error(), ParseError::bad_framing);
  EXPECT_EQ(parse_sentence(std::string("$GP\x01HDT*00")).error(), ParseError::bad_framing);
  EXPECT_EQ(parse_sentence("$gphdt,274.07,T*23").error(), ParseError::bad_framing);
}

TEST(Sentence, EightyTwoCharactersIsTheLimit) {
  // 79 characters between '$' and CR LF is legal; 80 is not.
  std::string body79 = "GPTXT," + std::string(79 - 6 - 3, 'A');
  std::string s = frame_sentence(body79);
  ASSERT_EQ(s.size(), 82u);
  EXPECT_TRUE(parse_sentence(s).ok());
  std::string s83 = frame_sentence(body79 + "A");
  EXPECT_EQ(parse_sentence(s83).error(), ParseError::too_long);
}

TEST(Sentence, ProprietaryAddress) {
  const std::string line = frame_sentence("PFEC,GPatt,123.4,+1.2,-3.4");
  auto r = parse_sentence(line);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->proprietary());
  EXPECT_EQ(r->formatter, "FEC");
  EXPECT_EQ(r->field(0), "GPatt");
}

TEST(Sentence, SplitsDatagramIntoLines) {
  std::vector<std::string> lines;
  for_each_line("$A*00\r\n$B*00\n\n$C*00\r$D*00", [&](std::string_view l) { lines.emplace_back(l); });
  EXPECT_EQ(lines, (std::vector<std::string>{"$A*00", "$B*00", "$C*00", "$D*00"}));
}

TEST(Sentence, EveryFramedSentenceParsesBack) {
  // Property: frame_sentence always yields a line parse_sentence accepts with the same fields.
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> ch(0x20, 0x7e);
  std::uniform_int_distribution<int> len(0, 60);
  for (int i = 0; i < 2000; ++i) {
    std::string body = "IIXYZ,";
    const int n = len(rng);
    for (int k = 0; k < n; ++k) {
      char c = static_cast<char>(ch(rng));
      if (c == '*' || c == '$' || c == '!') c = ',';
      body.push_back(c);
    }
    const std::string line = frame_sentence(body);
    auto r = parse_sentence(line);
    ASSERT_TRUE(r.ok()) << body;
    EXPECT_EQ(r->address, "IIXYZ");
  }
}
