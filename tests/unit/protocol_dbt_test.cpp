#include <gtest/gtest.h>

#include "core/units.hpp"
#include "protocol/nmea/dbt.hpp"

using namespace echotwin::protocol;

namespace {
Result<DepthUnits> parse(const std::string& line) {
  auto s = parse_sentence(line);
  if (!s) return s.error();
  return parse_depth_units(*s);
}
}  // namespace

TEST(Dbt, RealGenericSounder) {
  auto d = parse("$SDDBT,7.7,f,2.3,M,1.3,F*05");  // sounder.log
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(*d->depth_m, 2.3);
  EXPECT_DOUBLE_EQ(*d->depth_ft, 7.7);
  EXPECT_DOUBLE_EQ(*d->depth_fathoms, 1.3);
}

TEST(Dbt, OnlyMetresFilled) {
  auto d = parse(frame_sentence("SDDBT,,f,22.5,M,,F"));
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(*d->depth_m, 22.5);
  EXPECT_FALSE(d->depth_ft);
}

TEST(Dbt, OnlyFeetFilledGivesMetres) {
  auto d = parse(frame_sentence("SDDBT,10.0,f,,M,,F"));
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(*d->depth_m, 3.048);
}

TEST(Dbt, WrongUnitLetterIsAnError) {
  EXPECT_EQ(parse(frame_sentence("SDDBT,7.7,M,2.3,M,1.3,F")).error(), ParseError::bad_field);
}

TEST(Dbt, FormatAllThreeUnitsConsistent) {
  const std::string s = format_depth_units("SD", "DBT", 12.34);
  EXPECT_EQ(s, frame_sentence("SDDBT,40.49,f,12.34,M,6.75,F"));
  auto d = parse(s);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(*d->depth_ft * echotwin::core::metres_per_foot, 12.34, 0.005 * echotwin::core::metres_per_foot);
  EXPECT_NEAR(*d->depth_fathoms * echotwin::core::metres_per_fathom, 12.34, 0.005 * echotwin::core::metres_per_fathom);
}

TEST(Dbt, NoDepthHasEmptySlots) {
  EXPECT_EQ(format_depth_units("SD", "DBT", std::nullopt), frame_sentence("SDDBT,,f,,M,,F"));
  auto d = parse(format_depth_units("SD", "DBK", std::nullopt));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->formatter, "DBK");
  EXPECT_FALSE(d->depth_m);
}
