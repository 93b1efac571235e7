#include "protocol/nmea/psxn23.hpp"

#include <cmath>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

bool is_psxn23(const Sentence& s) { return s.address == "PSXN" && s.field(0) == "23"; }

Result<Psxn23> parse_psxn23(const Sentence& s) {
  if (!is_psxn23(s)) return ParseError::unknown_sentence;
  if (s.field_count < 5) return ParseError::missing_field;
  auto r = fields::number(s.field(1));
  auto p = fields::number(s.field(2));
  auto h = fields::number(s.field(3));
  auto hv = fields::number(s.field(4));
  if (!r || !p || !h || !hv) return ParseError::bad_field;
  if ((*r && std::abs(**r) > 180.0) || (*p && std::abs(**p) > 90.0) || (*h && (**h < 0.0 || **h > 360.0)))
    return ParseError::bad_field;
  if (*hv && std::abs(**hv) > 100.0) return ParseError::bad_field;
  return Psxn23{*r, *p, *h, *hv};
}

std::string format_psxn23(const Psxn23& p) {
  return frame_sentence("PSXN,23," + fields::fixed(p.roll_deg, 2) + ',' + fields::fixed(p.pitch_deg, 2) + ',' +
                        fields::fixed(p.heading_deg, 2) + ',' + fields::fixed(p.heave_down_m, 2));
}

}  // namespace echotwin::protocol
