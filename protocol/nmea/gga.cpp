#include "protocol/nmea/gga.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Gga> parse_gga(const Sentence& s) {
  if (s.formatter != "GGA") return ParseError::unknown_sentence;
  if (s.field_count < 6) return ParseError::missing_field;
  Gga g;
  g.talker = std::string(s.talker);
  const auto t = fields::position_time(s.field(0));
  auto p = fields::position(s.field(1), s.field(2), s.field(3), s.field(4));
  auto q = fields::integer(s.field(5));
  auto n = fields::integer(s.field(6));
  auto h = fields::number(s.field(7));
  auto a = fields::number(s.field(8));
  auto gs = fields::number(s.field(10));
  if (!p || !q || !n || !h || !a || !gs) return ParseError::bad_field;
  g.utc_time_of_day_s = t.time_of_day_s;
  g.time_unusable = t.damaged;
  g.position = *p;
  g.quality = q->value_or(0);
  g.satellites = *n;
  g.hdop = *h;
  g.altitude_m = *a;
  g.geoid_separation_m = *gs;
  // Quality 0 means "fix not available": a position that comes with it is not trusted.
  if (g.quality == 0) g.position.reset();
  return g;
}

std::string format_gga(const Gga& g) {
  std::string b = g.talker + "GGA,";
  b += g.utc_time_of_day_s ? fields::time_of_day(*g.utc_time_of_day_s) : "";
  b += ',';
  b += g.position ? fields::latitude(g.position->lat_deg) + "," + fields::longitude(g.position->lon_deg) : ",,,";
  b += ',' + std::to_string(g.quality) + ',';
  if (g.satellites) {
    if (*g.satellites < 10) b += '0';
    b += std::to_string(*g.satellites);
  }
  b += ',' + fields::fixed(g.hdop, 1) + ',' + fields::fixed(g.altitude_m, 1) + ",M," +
       fields::fixed(g.geoid_separation_m, 1) + ",M,,";
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
