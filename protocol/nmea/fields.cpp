#include "protocol/nmea/fields.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace echotwin::protocol::fields {

namespace {

bool parse_double(std::string_view f, double& out) {
  if (f.empty()) return false;
  const char* b = f.data();
  const char* e = f.data() + f.size();
  if (*b == '+') ++b;  // from_chars refuses a leading '+', which some talkers send
  if (b == e) return false;
  auto [p, ec] = std::from_chars(b, e, out, std::chars_format::fixed);
  return ec == std::errc{} && p == e && std::isfinite(out);
}

bool all_digits(std::string_view f) {
  for (char c : f)
    if (c < '0' || c > '9') return false;
  return !f.empty();
}

// ddmm.mm or dddmm.mm: degrees are all digits before the last two integer digits.
bool parse_degrees_minutes(std::string_view f, int degree_digits, double& deg) {
  const std::size_t dot = f.find('.');
  const std::size_t int_len = dot == std::string_view::npos ? f.size() : dot;
  if (int_len < 3 || int_len > static_cast<std::size_t>(degree_digits) + 2) return false;
  if (!all_digits(f.substr(0, int_len))) return false;
  double d = 0, m = 0;
  if (!parse_double(f.substr(0, int_len - 2), d)) return false;
  if (!parse_double(f.substr(int_len - 2), m)) return false;
  if (m >= 60.0) return false;
  deg = d + m / 60.0;
  return true;
}

}  // namespace

Result<std::optional<double>> number(std::string_view f) {
  if (f.empty()) return std::optional<double>{};
  double x = 0;
  if (!parse_double(f, x)) return ParseError::bad_field;
  return std::optional<double>{x};
}

Result<std::optional<int>> integer(std::string_view f) {
  if (f.empty()) return std::optional<int>{};
  int x = 0;
  auto [p, ec] = std::from_chars(f.data(), f.data() + f.size(), x);
  if (ec != std::errc{} || p != f.data() + f.size() || x < 0) return ParseError::bad_field;
  return std::optional<int>{x};
}

Result<std::optional<char>> character(std::string_view f) {
  if (f.empty()) return std::optional<char>{};
  if (f.size() != 1) return ParseError::bad_field;
  return std::optional<char>{f[0]};
}

Result<std::optional<bool>> status_av(std::string_view f) {
  if (f.empty()) return std::optional<bool>{};
  if (f == "A") return std::optional<bool>{true};
  if (f == "V") return std::optional<bool>{false};
  return ParseError::bad_field;
}

Result<std::optional<double>> signed_by_letter(std::string_view value, std::string_view letter, char pos, char neg) {
  auto v = number(value);
  if (!v) return v.error();
  if (!*v) {
    if (!letter.empty() && letter.size() != 1) return ParseError::bad_field;
    return std::optional<double>{};
  }
  if (letter.size() != 1 || (letter[0] != pos && letter[0] != neg)) return ParseError::bad_field;
  return std::optional<double>{letter[0] == neg ? -**v : **v};
}

bool marker_ok(std::string_view f, std::string_view expected) { return f.empty() || f == expected; }

Result<std::optional<double>> time_of_day_s(std::string_view f) {
  if (f.empty()) return std::optional<double>{};
  if (f.size() < 6 || !all_digits(f.substr(0, 6))) return ParseError::bad_field;
  const int hh = (f[0] - '0') * 10 + (f[1] - '0');
  const int mm = (f[2] - '0') * 10 + (f[3] - '0');
  double ss = 0;
  if (!parse_double(f.substr(4), ss)) return ParseError::bad_field;
  // 60 allows a leap second.
  if (hh > 23 || mm > 59 || ss >= 61.0) return ParseError::bad_field;
  return std::optional<double>{hh * 3600.0 + mm * 60.0 + ss};
}

PositionTime position_time(std::string_view f) {
  auto t = time_of_day_s(f);
  if (!t) return PositionTime{std::nullopt, true};
  return PositionTime{*t, false};
}

Result<std::optional<core::GeoPoint>> position(std::string_view lat, std::string_view ns, std::string_view lon,
                                               std::string_view ew) {
  if (lat.empty() && lon.empty()) return std::optional<core::GeoPoint>{};
  double la = 0, lo = 0;
  if (!parse_degrees_minutes(lat, 2, la) || !parse_degrees_minutes(lon, 3, lo)) return ParseError::bad_field;
  if (ns == "S") la = -la;
  else if (ns != "N") return ParseError::bad_field;
  if (ew == "W") lo = -lo;
  else if (ew != "E") return ParseError::bad_field;
  if (std::abs(la) > 90.0 || std::abs(lo) > 180.0) return ParseError::bad_field;
  return std::optional<core::GeoPoint>{core::GeoPoint{la, lo}};
}

std::string fixed(double x, int decimals) {
  char buf[64];
  // Avoid "-0.00" for values that round to zero.
  const double scale = std::pow(10.0, decimals);
  if (std::round(x * scale) == 0.0) x = 0.0;
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

std::string fixed(const std::optional<double>& x, int decimals) { return x ? fixed(*x, decimals) : std::string{}; }

std::string time_of_day(double seconds_of_day) {
  // Round to centiseconds first so 59.999 s never prints as "60.00".
  long long cs = std::llround(seconds_of_day * 100.0);
  cs %= 86400LL * 100;
  if (cs < 0) cs += 86400LL * 100;
  const int hh = static_cast<int>(cs / 360000);
  const int mm = static_cast<int>(cs / 6000 % 60);
  const double ss = static_cast<double>(cs % 6000) / 100.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d%02d%05.2f", hh, mm, ss);
  return buf;
}

namespace {
std::string degrees_minutes(double value_deg, int degree_digits, char pos, char neg) {
  const double a = std::abs(value_deg);
  // Work in 1e-5 minutes so rounding carries into the degrees correctly.
  long long units = std::llround(a * 60.0 * 100000.0);
  const long long deg = units / (60LL * 100000);
  const long long rem = units % (60LL * 100000);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%0*lld%02lld.%05lld,%c", degree_digits, deg, rem / 100000, rem % 100000,
                value_deg < 0 ? neg : pos);
  return buf;
}
}  // namespace

std::string latitude(double lat_deg) { return degrees_minutes(lat_deg, 2, 'N', 'S'); }
std::string longitude(double lon_deg) { return degrees_minutes(lon_deg, 3, 'E', 'W'); }

}  // namespace echotwin::protocol::fields
