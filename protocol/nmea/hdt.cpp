#include "protocol/nmea/hdt.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Hdt> parse_hdt(const Sentence& s) {
  if (s.formatter != "HDT") return ParseError::unknown_sentence;
  if (s.field_count < 1) return ParseError::missing_field;
  Hdt h;
  h.talker = std::string(s.talker);
  auto v = fields::number(s.field(0));
  if (!v) return ParseError::bad_field;
  if (*v && (**v < 0.0 || **v > 360.0)) return ParseError::bad_field;
  if (s.field_count > 1 && !s.field(1).empty() && s.field(1) != "T") return ParseError::bad_field;
  h.heading_deg = *v;
  return h;
}

std::string format_hdt(const Hdt& h) { return frame_sentence(h.talker + "HDT," + fields::fixed(h.heading_deg, 1) + ",T"); }

}  // namespace echotwin::protocol
