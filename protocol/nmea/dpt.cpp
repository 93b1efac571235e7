#include "protocol/nmea/dpt.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Dpt> parse_dpt(const Sentence& s) {
  if (s.formatter != "DPT") return ParseError::unknown_sentence;
  if (s.field_count < 2) return ParseError::missing_field;
  Dpt d;
  d.talker = std::string(s.talker);
  auto depth = fields::number(s.field(0));
  auto offset = fields::number(s.field(1));
  auto range = fields::number(s.field(2));
  if (!depth || !offset || !range) return ParseError::bad_field;
  if (*depth && **depth < 0.0) return ParseError::bad_field;
  d.depth_below_transducer_m = *depth;
  d.offset_m = *offset;
  d.range_m = *range;
  return d;
}

std::string format_dpt(const Dpt& d) {
  std::string b = d.talker + "DPT," + fields::fixed(d.depth_below_transducer_m, 2) + ',' + fields::fixed(d.offset_m, 2);
  if (d.range_m) b += ',' + fields::fixed(*d.range_m, 0);
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
