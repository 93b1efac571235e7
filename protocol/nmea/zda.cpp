#include "protocol/nmea/zda.hpp"

#include <charconv>
#include <cstdio>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

namespace {
Result<std::optional<int>> signed_integer(std::string_view f) {
  if (f.empty()) return std::optional<int>{};
  int x = 0;
  const char* b = f.data();
  if (*b == '+') ++b;
  auto [p, ec] = std::from_chars(b, f.data() + f.size(), x);
  if (ec != std::errc{} || p != f.data() + f.size()) return ParseError::bad_field;
  return std::optional<int>{x};
}
}  // namespace

std::optional<double> Zda::utc_epoch_s() const {
  if (!utc_time_of_day_s || !date) return std::nullopt;
  return protocol::utc_epoch_s(*date, *utc_time_of_day_s);
}

Result<Zda> parse_zda(const Sentence& s) {
  if (s.formatter != "ZDA") return ParseError::unknown_sentence;
  if (s.field_count < 4) return ParseError::missing_field;
  auto t = fields::time_of_day_s(s.field(0));
  auto d = fields::integer(s.field(1));
  auto m = fields::integer(s.field(2));
  auto y = fields::integer(s.field(3));
  auto zh = signed_integer(s.field(4));
  auto zm = signed_integer(s.field(5));
  if (!t || !d || !m || !y || !zh || !zm) return ParseError::bad_field;
  Zda z;
  z.talker = std::string(s.talker);
  z.utc_time_of_day_s = *t;
  if (*d || *m || *y) {
    if (!*d || !*m || !*y) return ParseError::bad_field;
    if (**d < 1 || **d > 31 || **m < 1 || **m > 12 || **y < 1980 || **y > 9999) return ParseError::bad_field;
    z.date = CalendarDate{**y, **m, **d};
  }
  if ((*zh && (**zh < -13 || **zh > 13)) || (*zm && (**zm < -59 || **zm > 59))) return ParseError::bad_field;
  z.zone_hours = *zh;
  z.zone_minutes = *zm;
  return z;
}

std::string format_zda(const Zda& z) {
  std::string b = z.talker + "ZDA,";
  if (z.utc_time_of_day_s) b += fields::time_of_day(*z.utc_time_of_day_s);
  char buf[48];
  if (z.date)
    std::snprintf(buf, sizeof buf, ",%02d,%02d,%04d,", z.date->day, z.date->month, z.date->year);
  else
    std::snprintf(buf, sizeof buf, ",,,,");
  b += buf;
  if (z.zone_hours) {
    // "-01" as in the real capture, "02" for east of Greenwich.
    std::snprintf(buf, sizeof buf, *z.zone_hours < 0 ? "%03d" : "%02d", *z.zone_hours);
    b += buf;
  }
  b += ',';
  if (z.zone_minutes) {
    std::snprintf(buf, sizeof buf, "%02d", *z.zone_minutes);
    b += buf;
  }
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
