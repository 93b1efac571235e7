// PFEC,GPatt (Furuno satellite compass). No public capture in our corpus: the sentence is built
// from the layout in the Furuno SC-120 manual (p. A-6) and checksummed here.
#include <gtest/gtest.h>

#include "nmea_test_util.hpp"
#include "protocol/nmea/pfec_gpatt.hpp"

using namespace echotwin::protocol;
using test::parse_with;

TEST(PfecGpatt, ManualLayout) {
  auto p = parse_with(parse_pfec_gpatt, frame_sentence("PFEC,GPatt,123.4,+01.5,-02.5"));
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(*p->heading_deg, 123.4);
  EXPECT_DOUBLE_EQ(*p->pitch_deg, 1.5);
  EXPECT_DOUBLE_EQ(*p->roll_deg, -2.5);
}

TEST(PfecGpatt, VersionOneHasNoChecksum) {
  EXPECT_EQ(parse_sentence("$PFEC,GPatt,123.4,+01.5,-02.5").error(), ParseError::missing_checksum);
  auto s = parse_sentence("$PFEC,GPatt,123.4,+01.5,-02.5", FrameOptions{true});
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(parse_pfec_gpatt(*s).ok());
}

TEST(PfecGpatt, OtherPfecSentencesAreNotThis) {
  EXPECT_EQ(parse_with(parse_pfec_gpatt, frame_sentence("PFEC,GPint,RMC06")).error(), ParseError::unknown_sentence);
}

TEST(PfecGpatt, RoundTrip) {
  PfecGpatt p{0.5, -10.0, 20.5};
  EXPECT_EQ(*parse_with(parse_pfec_gpatt, format_pfec_gpatt(p)), p);
}
