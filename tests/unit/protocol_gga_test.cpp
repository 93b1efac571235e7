#include <gtest/gtest.h>

#include "protocol/nmea/gga.hpp"

using namespace echotwin::protocol;

namespace {
Gga parse(const std::string& line) {
  auto s = parse_sentence(line);
  EXPECT_TRUE(s.ok()) << line;
  auto g = parse_gga(*s);
  EXPECT_TRUE(g.ok()) << line;
  return g.ok() ? *g : Gga{};
}
}  // namespace

TEST(Gga, RealZeusCapture) {
  // bundg_zeus_9.log; gpsd's .chk gives lat 52.850157, lon 5.313620.
  const Gga g = parse("$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4B");
  ASSERT_TRUE(g.position);
  EXPECT_NEAR(g.position->lat_deg, 52.0 + 51.0094 / 60.0, 1e-12);
  EXPECT_NEAR(g.position->lon_deg, 5.0 + 18.8172 / 60.0, 1e-12);
  EXPECT_EQ(g.quality, 1);
  EXPECT_EQ(g.satellites, 12);
  EXPECT_DOUBLE_EQ(*g.hdop, 0.60);
  EXPECT_DOUBLE_EQ(*g.altitude_m, -4.0);
  EXPECT_DOUBLE_EQ(*g.utc_time_of_day_s, 9 * 3600 + 47 * 60 + 36);
}

TEST(Gga, RealWesternHemisphereWithEmptyFields) {
  // saab-r4.log: six-decimal minutes, west longitude, empty satellites/HDOP/altitude.
  const Gga g = parse("$GPGGA,130711,5012.790800,N,00806.879600,W,2,,,,,,,*6A");
  ASSERT_TRUE(g.position);
  EXPECT_NEAR(g.position->lat_deg, 50.0 + 12.7908 / 60.0, 1e-12);
  EXPECT_NEAR(g.position->lon_deg, -(8.0 + 6.8796 / 60.0), 1e-12);
  EXPECT_FALSE(g.satellites);
  EXPECT_FALSE(g.hdop);  // empty is absent, never 0
  EXPECT_FALSE(g.altitude_m);
}

TEST(Gga, NoFixHasNoPosition) {
  const Gga g = parse("$GPGGA,,,,,,0,,,,M,,M,,*66");  // hemi.log
  EXPECT_FALSE(g.position);
  EXPECT_FALSE(g.utc_time_of_day_s);
}

TEST(Gga, BadFieldsAreErrors) {
  for (const char* body : {"GPGGA,094736,52X1.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,",
                           "GPGGA,094736,5251.0094,Q,00518.8172,E,1,12,0.60,-4,M,46.8,M,,",
                           "GPGGA,094736,5261.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,"}) {
    const std::string line = frame_sentence(body);
    auto s = parse_sentence(line);
    ASSERT_TRUE(s.ok());
    auto g = parse_gga(*s);
    ASSERT_FALSE(g.ok()) << body;
    EXPECT_EQ(g.error(), ParseError::bad_field);
  }
  const std::string line = frame_sentence("GPGGA,094736,5251.0094");
  auto s = parse_sentence(line);
  EXPECT_EQ(parse_gga(*s).error(), ParseError::missing_field);
}

TEST(Gga, ADamagedTimeKeepsThePosition) {
  // Bridge Command 5.10.1 writes ".00" where the time belongs; an hour of 25 is damage too. The
  // position beside it is sound: kept, with the time marked unusable (not a bad_field).
  for (const char* body : {"GPGGA,.00,5000.7200,N,01000.3000,W,1,12,0.0,0.0,M,0.0,M,,",
                           "GPGGA,256100,5000.7200,N,01000.3000,W,1,12,0.0,0.0,M,0.0,M,,"}) {
    const Gga g = parse(frame_sentence(body));
    EXPECT_TRUE(g.time_unusable) << body;
    EXPECT_FALSE(g.utc_time_of_day_s) << body;
    ASSERT_TRUE(g.position) << body;
    EXPECT_NEAR(g.position->lat_deg, 50.0 + 0.72 / 60.0, 1e-12);
    EXPECT_NEAR(g.position->lon_deg, -(10.0 + 0.3 / 60.0), 1e-12);
  }
  EXPECT_FALSE(parse("$GPGGA,094736,5251.0094,N,00518.8172,E,1,12,0.60,-4,M,46.8,M,,*4B").time_unusable);
  EXPECT_FALSE(parse(frame_sentence("GPGGA,,,,,,0,,,,M,,M,,")).time_unusable);  // empty is absent, not damaged
}

TEST(Gga, FormatParsesBackToTheSamePosition) {
  Gga g;
  g.utc_time_of_day_s = 12 * 3600 + 34 * 60 + 56.78;
  g.position = echotwin::core::GeoPoint{-33.856789123, 151.215432198};
  g.quality = 1;
  g.satellites = 9;
  g.hdop = 0.8;
  g.altitude_m = 12.3;
  g.geoid_separation_m = -20.1;
  const std::string line = format_gga(g);
  EXPECT_LE(line.size(), max_sentence_chars);
  const Gga back = parse(line);
  // 1e-5 minute = 1.7e-7 degree, about 2 cm.
  EXPECT_NEAR(back.position->lat_deg, g.position->lat_deg, 1e-7);
  EXPECT_NEAR(back.position->lon_deg, g.position->lon_deg, 1e-7);
  EXPECT_NEAR(*back.utc_time_of_day_s, *g.utc_time_of_day_s, 1e-9);
  EXPECT_EQ(back.satellites, 9);
  EXPECT_EQ(back.geoid_separation_m, -20.1);
}
