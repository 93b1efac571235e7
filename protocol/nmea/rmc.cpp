#include "protocol/nmea/rmc.hpp"

#include <cmath>
#include <cstdio>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

namespace {

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
long long days_from_civil(int y, int m, int d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long long>(doe) - 719468;
}

bool digits(std::string_view f) {
  for (char c : f)
    if (c < '0' || c > '9') return false;
  return true;
}

int num(std::string_view f) {
  int x = 0;
  for (char c : f) x = x * 10 + (c - '0');
  return x;
}

Result<std::optional<CalendarDate>> parse_date(std::string_view f) {
  if (f.empty()) return std::optional<CalendarDate>{};
  if (!digits(f)) return ParseError::bad_field;
  CalendarDate d;
  if (f.size() == 6) {  // ddmmyy; two-digit years pivot at 1980 (GPS epoch), as gpsd does
    d.day = num(f.substr(0, 2));
    d.month = num(f.substr(2, 2));
    const int yy = num(f.substr(4, 2));
    d.year = yy < 80 ? 2000 + yy : 1900 + yy;
  } else if (f.size() == 8) {  // Bridge Command: YYYYMMDD
    d.year = num(f.substr(0, 4));
    d.month = num(f.substr(4, 2));
    d.day = num(f.substr(6, 2));
  } else {
    return ParseError::bad_field;
  }
  if (d.month < 1 || d.month > 12 || d.day < 1 || d.day > 31) return ParseError::bad_field;
  return std::optional<CalendarDate>{d};
}

}  // namespace

double utc_epoch_s(const CalendarDate& d, double time_of_day_s) {
  return static_cast<double>(days_from_civil(d.year, d.month, d.day)) * 86400.0 + time_of_day_s;
}

CalendarDate utc_date_of(double t_s) {
  long long z = static_cast<long long>(std::floor(t_s / 86400.0)) + 719468;
  const long long era = (z >= 0 ? z : z - 146096) / 146097;
  const unsigned doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  CalendarDate d;
  d.day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  d.month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  d.year = static_cast<int>(yoe + era * 400 + (d.month <= 2));
  return d;
}

Result<Rmc> parse_rmc(const Sentence& s) {
  if (s.formatter != "RMC") return ParseError::unknown_sentence;
  if (s.field_count < 9) return ParseError::missing_field;
  Rmc r;
  r.talker = std::string(s.talker);
  const auto t = fields::position_time(s.field(0));
  auto st = fields::character(s.field(1));
  auto p = fields::position(s.field(2), s.field(3), s.field(4), s.field(5));
  auto sog = fields::number(s.field(6));
  auto cog = fields::number(s.field(7));
  auto date = parse_date(s.field(8));
  auto var = fields::number(s.field(9));
  auto mode = fields::character(s.field(11));
  if (!st || !p || !sog || !cog || !date || !var || !mode) return ParseError::bad_field;
  if (*st && **st != 'A' && **st != 'V') return ParseError::bad_field;
  r.utc_time_of_day_s = t.time_of_day_s;
  r.time_unusable = t.damaged;
  r.valid = *st == 'A';
  r.position = *p;
  r.sog_kn = *sog;
  r.cog_deg = *cog;
  r.date = *date;
  if (*var) {
    const std::string_view ew = s.field(10);
    if (ew != "E" && ew != "W") return ParseError::bad_field;
    r.magnetic_variation_deg = ew == "W" ? -**var : **var;
  }
  r.mode = *mode;
  // Mode N means "data not valid" even when a talker still says A.
  if (r.mode == 'N') r.valid = false;
  return r;
}

std::string format_rmc(const Rmc& r) {
  std::string b = r.talker + "RMC,";
  b += r.utc_time_of_day_s ? fields::time_of_day(*r.utc_time_of_day_s) : "";
  b += r.valid ? ",A," : ",V,";
  b += r.position ? fields::latitude(r.position->lat_deg) + "," + fields::longitude(r.position->lon_deg) : ",,,";
  b += ',' + fields::fixed(r.sog_kn, 1) + ',' + fields::fixed(r.cog_deg, 1) + ',';
  if (r.date) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%02d%02d%02d", r.date->day % 100, r.date->month % 100, r.date->year % 100);
    b += buf;
  }
  b += ',';
  if (r.magnetic_variation_deg)
    b += fields::fixed(std::abs(*r.magnetic_variation_deg), 1) + (*r.magnetic_variation_deg < 0 ? ",W" : ",E");
  else
    b += ',';
  b += ',';
  if (r.mode) b += *r.mode;
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
