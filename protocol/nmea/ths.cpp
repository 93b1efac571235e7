#include "protocol/nmea/ths.hpp"

#include <string_view>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Ths> parse_ths(const Sentence& s) {
  if (s.formatter != "THS") return ParseError::unknown_sentence;
  if (s.field_count < 2) return ParseError::missing_field;
  auto h = fields::number(s.field(0));
  if (!h) return ParseError::bad_field;
  if (*h && (**h < 0.0 || **h > 360.0)) return ParseError::bad_field;
  const std::string_view m = s.field(1);
  if (m.size() != 1 || std::string_view("AEMSV").find(m[0]) == std::string_view::npos) return ParseError::bad_field;
  Ths t;
  t.talker = std::string(s.talker);
  t.heading_deg = *h;
  t.mode = m[0];
  return t;
}

std::string format_ths(const Ths& t) {
  return frame_sentence(t.talker + "THS," + fields::fixed(t.heading_deg, 2) + ',' + std::string(1, t.mode));
}

}  // namespace echotwin::protocol
