// The sentence registry (protocol/nmea/registry.hpp): every row decodes through decode_sentence,
// names are unique, ignored kinds are known and decoded to Ignored.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "protocol/nmea/describe.hpp"
#include "protocol/nmea/observe.hpp"
#include "protocol/nmea/registry.hpp"

using namespace echotwin::protocol;

namespace {
Result<Decoded> decode(const std::string& body) {
  const std::string line = frame_sentence(body);
  auto s = parse_sentence(line);
  if (!s) return s.error();
  return decode_sentence(*s);
}
}  // namespace

TEST(Registry, NamesAreUniqueAndEveryAlternativeHasARow) {
  std::set<std::string_view> names;
  std::set<std::size_t> indices;
  for (const auto& r : sentence_rows()) {
    EXPECT_TRUE(names.insert(r.name).second) << r.name;
    EXPECT_EQ(r.formatter.empty(), r.proprietary != nullptr) << r.name;
    indices.insert(r.index);
  }
  EXPECT_EQ(indices.size(), std::variant_size_v<Decoded>);
  EXPECT_EQ(decoded_index_name(Decoded(DepthUnits{}).index()), "DBT_DBS_DBK");
  EXPECT_EQ(decoded_index_name(Decoded(Ignored{"RPM"}).index()), "ignored");
  EXPECT_EQ(decoded_index_name(0), "GGA");
}

TEST(Registry, BridgeCommandsOtherSentencesAreIgnoredNotRefused) {
  // The formats Bridge Command writes (bridgecommand/bc src/NMEA.cpp).
  for (const char* body : {"IIRPM,S,1,72.0,100,A", "IIRSA,-3.5,A,,V", "RATTM,01,1.20,45.0,T,8.0,180.0,T,0.5,3.0,N,TGT01,T,,120000.00,A",
                           "AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0"}) {
    auto d = decode(body);
    ASSERT_TRUE(d.ok()) << body;
    ASSERT_TRUE(std::holds_alternative<Ignored>(*d)) << body;
    EXPECT_EQ(decoded_kind(*d), std::string_view(body + 2, 3));
    EXPECT_EQ(observations_of(*d).count, 0u);
  }
  // A kind without a row stays unknown.
  EXPECT_EQ(decode("WIMWV,214.8,R,0.1,K,A").error(), ParseError::unknown_sentence);
}

TEST(Registry, EveryDecodedKindAnswersToItsName) {
  EXPECT_EQ(decoded_kind(*decode("SDDBS,44.0,f,13.4,M,7.3,F")), "DBS");
  EXPECT_EQ(decoded_kind(*decode("SDDBK,38.0,f,11.6,M,6.3,F")), "DBK");
  EXPECT_EQ(decoded_kind(*decode("RADTM,W84,,,,,,,")), "DTM");
  EXPECT_EQ(decoded_kind(*decode("PSXN,23,0.30,-0.97,298.57,0.13")), "PSXN23");
  EXPECT_EQ(fields_of(*decode("RADTM,W72,,,,,,,"))["wgs84"], false);
}

TEST(Registry, ADamagedTimeGivesThePositionWithoutATime) {
  auto d = decode("GPRMC,.00,A,5000.7200,N,01000.3000,W,8.5,91.5,20240101,,,A,S");
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(time_unusable(*d));
  const auto o = observations_of(*d);
  EXPECT_FALSE(o.time.time_of_day_s);
  EXPECT_FALSE(o.time.date_epoch_s);  // a date without its time would pair with another's time
  ASSERT_GE(o.count, 1u);
  EXPECT_EQ(o.items[0].quantity, echotwin::core::Quantity::position);
  EXPECT_FALSE(time_unusable(*decode("GPRMC,120000.00,A,5000.7200,N,01000.3000,W,8.5,91.5,20240101,,,A,S")));
}
