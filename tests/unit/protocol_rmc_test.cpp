#include <gtest/gtest.h>

#include "protocol/nmea/rmc.hpp"

using namespace echotwin::protocol;

namespace {
Result<Rmc> parse(const std::string& line) {
  auto s = parse_sentence(line);
  if (!s) return s.error();
  return parse_rmc(*s);
}
}  // namespace

TEST(Rmc, RealZeusCapture) {
  auto r = parse("$GPRMC,094737,A,5251.0093,N,00518.8170,E,5.6,230.5,200818,1.4,E,A*1F");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->valid);
  EXPECT_NEAR(r->position->lat_deg, 52.0 + 51.0093 / 60, 1e-12);
  EXPECT_DOUBLE_EQ(*r->sog_kn, 5.6);
  EXPECT_DOUBLE_EQ(*r->cog_deg, 230.5);
  EXPECT_EQ(*r->date, (CalendarDate{2018, 8, 20}));
  EXPECT_DOUBLE_EQ(*r->magnetic_variation_deg, 1.4);
  EXPECT_EQ(r->mode, 'A');
  // 2018-08-20T09:47:37Z
  EXPECT_DOUBLE_EQ(utc_epoch_s(*r->date, *r->utc_time_of_day_s), 1534758457.0);
}

TEST(Rmc, RealHumminbirdWestVariationNoMode) {
  auto r = parse("$INRMC,194101,A,4426.1130,N,07140.5596,W,5.2,77.3,160906,15.8,W*60");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->talker, "IN");
  EXPECT_NEAR(r->position->lon_deg, -(71.0 + 40.5596 / 60), 1e-12);
  EXPECT_DOUBLE_EQ(*r->magnetic_variation_deg, -15.8);
  EXPECT_FALSE(r->mode);
  EXPECT_EQ(*r->date, (CalendarDate{2006, 9, 16}));
}

TEST(Rmc, BridgeCommandEightDigitDate) {
  auto r = parse(frame_sentence("GPRMC,101530,A,5030.1234,N,00130.5678,W,12.0,45.0,20261213,,"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r->date, (CalendarDate{2026, 12, 13}));
}

TEST(Rmc, StatusVIsNotValid) {
  auto r = parse(frame_sentence("GPRMC,101530,V,,,,,,,131226,,"));
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->valid);
  EXPECT_FALSE(r->position);
}

TEST(Rmc, BadDateIsAnError) {
  EXPECT_EQ(parse(frame_sentence("GPRMC,101530,A,5030.1,N,00130.5,W,1,2,321326,,")).error(), ParseError::bad_field);
  EXPECT_EQ(parse(frame_sentence("GPRMC,101530,X,5030.1,N,00130.5,W,1,2,131226,,")).error(), ParseError::bad_field);
}

TEST(Rmc, CivilDateRoundTrip) {
  for (double t : {0.0, 951782400.0, 1765584000.0, 4102444800.0 - 1.0}) {
    const auto d = utc_date_of(t);
    EXPECT_DOUBLE_EQ(utc_epoch_s(d, std::fmod(t, 86400.0)), t);
  }
  EXPECT_EQ(utc_date_of(951782400.0), (CalendarDate{2000, 2, 29}));
}

TEST(Rmc, FormatRoundTrip) {
  Rmc r;
  r.utc_time_of_day_s = 3600.5;
  r.valid = true;
  r.position = echotwin::core::GeoPoint{50.1, -10.1};
  r.sog_kn = 10.0;
  r.cog_deg = 359.9;
  r.date = CalendarDate{2026, 12, 13};
  r.magnetic_variation_deg = -3.5;
  r.mode = 'A';
  auto back = parse(format_rmc(r));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->date, r.date);
  EXPECT_EQ(back->magnetic_variation_deg, r.magnetic_variation_deg);
  EXPECT_NEAR(back->position->lat_deg, 50.1, 1e-7);
  EXPECT_NEAR(back->position->lon_deg, -10.1, 1e-7);
  EXPECT_EQ(back->cog_deg, 359.9);
}

TEST(Rmc, BridgeCommand5101DamagedTimeKeepsThePosition) {
  // Bridge Command 5.10.1 (fixed in 5.10.3) writes ".00" for the time; the rest is sound.
  auto r = parse(frame_sentence("GPRMC,.00,A,5000.7200,N,01000.3000,W,8.5,91.5,20240101,,,A,S"));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->time_unusable);
  EXPECT_FALSE(r->utc_time_of_day_s);
  EXPECT_TRUE(r->valid);
  EXPECT_NEAR(r->position->lat_deg, 50.0 + 0.72 / 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(*r->sog_kn, 8.5);
  // Damage elsewhere is still an error of the sentence.
  EXPECT_EQ(parse(frame_sentence("GPRMC,.00,A,50X0.7200,N,01000.3000,W,8.5,91.5,20240101,,,A,S")).error(),
            ParseError::bad_field);
}
