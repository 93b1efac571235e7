// Datagrams: plain, TAG-blocked and IEC 61162-450, several sentences each, CR/LF variants.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"

using namespace echotwin::protocol;
using echotwin::core::Quantity;

namespace {
struct Outcome {
  bool ok;
  ParseError error;
  std::string address;
  bool tagged;
  bool iec450;
};
std::vector<Outcome> run(std::string_view d, FrameOptions o = {}) {
  std::vector<Outcome> out;
  for_each_sentence(d, o, [&](Result<TaggedSentence>&& r) {
    if (r) out.push_back({true, ParseError::empty, std::string(r->sentence.address), r->tag.has_value(), r->iec450});
    else out.push_back({false, r.error(), "", false, false});
  });
  return out;
}
}  // namespace

TEST(Datagram, SeveralPlainSentencesWithMixedLineEnds) {
  auto o = run("$GPHDT,274.07,T*03\r\n$SDDBT,7.7,f,2.3,M,1.3,F*05\n$HEROT,0.0,A*2B\r");
  ASSERT_EQ(o.size(), 3u);
  EXPECT_EQ(o[0].address, "GPHDT");
  EXPECT_EQ(o[1].address, "SDDBT");
  EXPECT_EQ(o[2].address, "HEROT");
}

TEST(Datagram, Iec450HeaderAndTagBlocks) {
  const std::string d = format_iec450("SD0001", 1, 1704110400.0, "$SDDPT,12.3,0.5*62\r\n");
  EXPECT_EQ(d.substr(0, 6), std::string("UdPbC\0", 6));
  auto o = run(d);
  ASSERT_EQ(o.size(), 1u);
  ASSERT_TRUE(o[0].ok);
  EXPECT_TRUE(o[0].tagged);
  EXPECT_TRUE(o[0].iec450);
  // Two tagged sentences in one -450 datagram.
  std::string two = d + "\\s:GP0001,c:1704110401*2D\\$GPHDT,274.07,T*03\r\n";
  auto o2 = run(two);
  ASSERT_EQ(o2.size(), 2u);
  EXPECT_TRUE(o2[1].iec450);
}

TEST(Datagram, BrokenHeaderOrTagGivesOneOutcome) {
  EXPECT_EQ(run(std::string("UdPbCX\\s:a*00\\$GPHDT,1,T*00")).at(0).error, ParseError::bad_framing);
  EXPECT_EQ(run("\\s:SD0001,n:1,c:1704110400*65$SDDPT,12.3,0.5*62").at(0).error, ParseError::bad_tag_block);
  EXPECT_EQ(run("\\s:SD0001,n:1,c:1704110400*66\\$SDDPT,12.3,0.5*62").at(0).error, ParseError::bad_tag_checksum);
  EXPECT_EQ(run("").size(), 1u);
  EXPECT_EQ(run("\r\n\r\n").at(0).error, ParseError::empty);
}

TEST(Datagram, TagTimeBecomesTheSentenceTime) {
  std::string d = "\\s:SD0001,n:1,c:1704110400*65\\$GPHDT,274.07,T*03";
  for_each_sentence(d, {}, [&](Result<TaggedSentence>&& r) {
    ASSERT_TRUE(r.ok());
    auto dec = decode_sentence(r->sentence);
    ASSERT_TRUE(dec.ok());
    auto obs = observations_of(*dec, &*r->tag);
    EXPECT_EQ(obs.time.epoch_s, 1704110400.0);
    ASSERT_EQ(obs.count, 1u);
    EXPECT_EQ(obs.items[0].quantity, Quantity::heading);
  });
}

TEST(Datagram, RandomBytesNeverCrashAndAlwaysGiveAnOutcome) {
  std::mt19937 rng(7);
  const std::string seed = format_iec450("SD0001", 1, 1704110400.0, "$SDDPT,12.3,0.5*62\r\n") + "$GPHDT,274.07,T*03\r\n";
  for (int i = 0; i < 20000; ++i) {
    std::string d = seed;
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int k = 0; k < edits; ++k) d[rng() % d.size()] = static_cast<char>(rng());
    std::size_t n = 0;
    for_each_sentence(d, {}, [&](Result<TaggedSentence>&& r) {
      ++n;
      if (r) (void)decode_sentence(r->sentence);
    });
    EXPECT_GE(n, 1u);
  }
}
