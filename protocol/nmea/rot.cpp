#include "protocol/nmea/rot.hpp"

#include <cmath>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

namespace {
// Far beyond any ship (a fast patrol craft turns at some 300 deg/min); larger values are garbage.
constexpr double max_rate_deg_per_min = 36000.0;
}  // namespace

Result<Rot> parse_rot(const Sentence& s) {
  if (s.formatter != "ROT") return ParseError::unknown_sentence;
  if (s.field_count < 2) return ParseError::missing_field;
  auto r = fields::number(s.field(0));
  auto st = fields::status_av(s.field(1));
  if (!r || !st) return ParseError::bad_field;
  if (*r && std::abs(**r) > max_rate_deg_per_min) return ParseError::bad_field;
  Rot out;
  out.talker = std::string(s.talker);
  out.rate_deg_per_min = *r;
  out.valid = st->value_or(false);
  return out;
}

std::string format_rot(const Rot& r) {
  return frame_sentence(r.talker + "ROT," + fields::fixed(r.rate_deg_per_min, 1) + (r.valid ? ",A" : ",V"));
}

}  // namespace echotwin::protocol
