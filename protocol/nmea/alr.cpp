#include "protocol/nmea/alr.hpp"

#include <cstdio>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Alr> parse_alr(const Sentence& s) {
  if (s.formatter != "ALR") return ParseError::unknown_sentence;
  if (s.field_count < 5) return ParseError::missing_field;
  auto t = fields::time_of_day_s(s.field(0));
  auto id = fields::integer(s.field(1));
  auto c = fields::status_av(s.field(2));
  auto a = fields::status_av(s.field(3));
  if (!t || !id || !c || !a) return ParseError::bad_field;
  if (!*id || **id > 999) return ParseError::bad_field;
  Alr out;
  out.talker = std::string(s.talker);
  out.utc_time_of_day_s = *t;
  out.alarm_id = **id;
  out.active = c->value_or(false);
  out.acknowledged = a->value_or(false);
  out.text = std::string(s.field(4));
  return out;
}

std::string format_alr(const Alr& a) {
  std::string b = a.talker + "ALR,";
  if (a.utc_time_of_day_s) b += fields::time_of_day(*a.utc_time_of_day_s);
  char id[8];
  std::snprintf(id, sizeof id, "%03d", a.alarm_id % 1000);
  b += ',';
  b += id;
  b += a.active ? ",A" : ",V";
  b += a.acknowledged ? ",A," : ",V,";
  // 82 = '$' + body + "*hh" + CR LF, so the body may have 76 characters.
  constexpr std::size_t max_body = max_sentence_chars - 6;
  for (char c : a.text) {
    if (b.size() >= max_body) break;
    const bool reserved = c == '*' || c == ',' || c == '$' || c == '!' || c == '\\' || c < 0x20 || c > 0x7e;
    b.push_back(reserved ? ' ' : c);
  }
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
