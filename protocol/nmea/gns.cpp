#include "protocol/nmea/gns.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Gns> parse_gns(const Sentence& s) {
  if (s.formatter != "GNS") return ParseError::unknown_sentence;
  if (s.field_count < 6) return ParseError::missing_field;
  Gns g;
  g.talker = std::string(s.talker);
  const auto t = fields::position_time(s.field(0));
  auto p = fields::position(s.field(1), s.field(2), s.field(3), s.field(4));
  auto n = fields::integer(s.field(6));
  auto h = fields::number(s.field(7));
  auto a = fields::number(s.field(8));
  auto gs = fields::number(s.field(9));
  if (!p || !n || !h || !a || !gs) return ParseError::bad_field;
  const std::string_view mode = s.field(5);
  if (mode.size() > 8) return ParseError::bad_field;
  for (char c : mode)
    if (c < 'A' || c > 'Z') return ParseError::bad_field;
  g.utc_time_of_day_s = t.time_of_day_s;
  g.time_unusable = t.damaged;
  g.position = *p;
  g.mode = std::string(mode);
  g.satellites = *n;
  g.hdop = *h;
  g.altitude_m = *a;
  g.geoid_separation_m = *gs;
  return g;
}

std::string format_gns(const Gns& g) {
  std::string b = g.talker + "GNS,";
  if (g.utc_time_of_day_s) b += fields::time_of_day(*g.utc_time_of_day_s);
  b += ',';
  b += g.position ? fields::latitude(g.position->lat_deg) + "," + fields::longitude(g.position->lon_deg) : ",,,";
  b += ',' + g.mode + ',';
  if (g.satellites) {
    if (*g.satellites < 10) b += '0';
    b += std::to_string(*g.satellites);
  }
  b += ',' + fields::fixed(g.hdop, 1) + ',' + fields::fixed(g.altitude_m, 1) + ',' + fields::fixed(g.geoid_separation_m, 1) +
       ",,";
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
