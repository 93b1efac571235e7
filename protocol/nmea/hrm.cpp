#include "protocol/nmea/hrm.hpp"

#include <cmath>
#include <cstdio>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Hrm> parse_hrm(const Sentence& s) {
  if (s.formatter != "HRM") return ParseError::unknown_sentence;
  if (s.field_count < 5) return ParseError::missing_field;
  auto heel = fields::number(s.field(0));
  auto per = fields::number(s.field(1));
  auto ap = fields::number(s.field(2));
  auto as = fields::number(s.field(3));
  auto st = fields::status_av(s.field(4));
  auto pp = fields::number(s.field(5));
  auto ps = fields::number(s.field(6));
  auto t = fields::time_of_day_s(s.field(7));
  auto d = fields::integer(s.field(8));
  auto m = fields::integer(s.field(9));
  if (!heel || !per || !ap || !as || !st || !pp || !ps || !t || !d || !m) return ParseError::bad_field;
  if (*heel && std::abs(**heel) > 180.0) return ParseError::bad_field;
  if ((*d && (**d < 1 || **d > 31)) || (*m && (**m < 1 || **m > 12))) return ParseError::bad_field;
  Hrm h;
  h.talker = std::string(s.talker);
  h.heel_deg = *heel;
  h.roll_period_s = *per;
  h.amplitude_port_deg = *ap;
  h.amplitude_starboard_deg = *as;
  h.valid = st->value_or(false);
  h.peak_port_deg = *pp;
  h.peak_starboard_deg = *ps;
  h.reset_time_of_day_s = *t;
  h.reset_day = *d;
  h.reset_month = *m;
  return h;
}

std::string format_hrm(const Hrm& h) {
  auto two = [](const std::optional<int>& v) {
    if (!v) return std::string();
    char buf[16];
    std::snprintf(buf, sizeof buf, "%02d", *v);
    return std::string(buf);
  };
  std::string b = h.talker + "HRM," + fields::fixed(h.heel_deg, 1) + ',' + fields::fixed(h.roll_period_s, 1) + ',' +
                  fields::fixed(h.amplitude_port_deg, 1) + ',' + fields::fixed(h.amplitude_starboard_deg, 1) +
                  (h.valid ? ",A," : ",V,") + fields::fixed(h.peak_port_deg, 1) + ',' +
                  fields::fixed(h.peak_starboard_deg, 1) + ',';
  if (h.reset_time_of_day_s) b += fields::time_of_day(*h.reset_time_of_day_s);
  b += ',' + two(h.reset_day) + ',' + two(h.reset_month);
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
