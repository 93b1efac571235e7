#include "protocol/nmea/hbt.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Hbt> parse_hbt(const Sentence& s) {
  if (s.formatter != "HBT") return ParseError::unknown_sentence;
  if (s.field_count < 3) return ParseError::missing_field;
  auto iv = fields::number(s.field(0));
  auto st = fields::status_av(s.field(1));
  auto seq = fields::integer(s.field(2));
  if (!iv || !st || !seq || !*seq || **seq > 9) return ParseError::bad_field;
  if (*iv && **iv < 0.0) return ParseError::bad_field;
  Hbt h;
  h.talker = std::string(s.talker);
  h.interval_s = *iv;
  h.normal = st->value_or(false);
  h.sequence = **seq;
  return h;
}

std::string format_hbt(const Hbt& h) {
  return frame_sentence(h.talker + "HBT," + fields::fixed(h.interval_s, 1) + (h.normal ? ",A," : ",V,") +
                        std::to_string(h.sequence % 10));
}

}  // namespace echotwin::protocol
