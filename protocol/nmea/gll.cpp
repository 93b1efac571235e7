#include "protocol/nmea/gll.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Gll> parse_gll(const Sentence& s) {
  if (s.formatter != "GLL") return ParseError::unknown_sentence;
  // Pre-2.3 talkers stop after the status; very old ones after the time.
  if (s.field_count < 4) return ParseError::missing_field;
  Gll g;
  g.talker = std::string(s.talker);
  auto p = fields::position(s.field(0), s.field(1), s.field(2), s.field(3));
  const auto t = fields::position_time(s.field(4));
  auto st = fields::status_av(s.field(5));
  auto m = fields::character(s.field(6));
  if (!p || !st || !m) return ParseError::bad_field;
  g.position = *p;
  g.utc_time_of_day_s = t.time_of_day_s;
  g.time_unusable = t.damaged;
  g.mode = *m;
  // Without a status (pre-NMEA-2.0 form) the position is taken as valid, as gpsd does.
  g.valid = st->value_or(true) && g.mode != 'N';
  return g;
}

std::string format_gll(const Gll& g) {
  std::string b = g.talker + "GLL,";
  b += g.position ? fields::latitude(g.position->lat_deg) + "," + fields::longitude(g.position->lon_deg) : ",,,";
  b += ',';
  if (g.utc_time_of_day_s) b += fields::time_of_day(*g.utc_time_of_day_s);
  b += g.valid ? ",A," : ",V,";
  if (g.mode) b += *g.mode;
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
