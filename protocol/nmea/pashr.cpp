#include "protocol/nmea/pashr.hpp"

#include <cmath>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

bool is_pashr_attitude(const Sentence& s) {
  if (s.address != "PASHR") return false;
  const std::string_view f = s.field(0);
  return f.empty() || (f[0] >= '0' && f[0] <= '9');
}

Result<Pashr> parse_pashr(const Sentence& s) {
  if (!is_pashr_attitude(s)) return ParseError::unknown_sentence;
  if (s.field_count < 6) return ParseError::missing_field;
  Pashr p;
  auto t = fields::time_of_day_s(s.field(0));
  auto h = fields::number(s.field(1));
  auto r = fields::number(s.field(3));
  auto pi = fields::number(s.field(4));
  auto hv = fields::number(s.field(5));
  auto rsd = fields::number(s.field(6));
  auto psd = fields::number(s.field(7));
  auto hsd = fields::number(s.field(8));
  auto aid = fields::integer(s.field(9));
  auto imu = fields::integer(s.field(10));
  if (!t || !h || !r || !pi || !hv || !rsd || !psd || !hsd || !aid || !imu) return ParseError::bad_field;
  if (!fields::marker_ok(s.field(2), "T")) return ParseError::bad_field;
  if ((*h && (**h < 0.0 || **h > 360.0)) || (*r && std::abs(**r) > 180.0) || (*pi && std::abs(**pi) > 90.0) ||
      (*hv && std::abs(**hv) > 100.0))
    return ParseError::bad_field;
  p.utc_time_of_day_s = *t;
  p.heading_deg = *h;
  p.roll_deg = *r;
  p.pitch_deg = *pi;
  p.heave_m = *hv;
  p.roll_sd_deg = *rsd;
  p.pitch_sd_deg = *psd;
  p.heading_sd_deg = *hsd;
  p.aiding_status = *aid;
  p.imu_status = *imu;
  return p;
}

std::string format_pashr(const Pashr& p) {
  auto sgn = [](const std::optional<double>& v) {
    if (!v) return std::string();
    const std::string t = fields::fixed(*v, 2);
    return t[0] == '-' ? t : "+" + t;
  };
  auto opt_int = [](const std::optional<int>& v) { return v ? std::to_string(*v) : std::string(); };
  std::string b = "PASHR,";
  if (p.utc_time_of_day_s) b += fields::time_of_day(*p.utc_time_of_day_s);
  b += ',' + fields::fixed(p.heading_deg, 2) + ",T," + sgn(p.roll_deg) + ',' + sgn(p.pitch_deg) + ',' + sgn(p.heave_m) +
       ',' + fields::fixed(p.roll_sd_deg, 3) + ',' + fields::fixed(p.pitch_sd_deg, 3) + ',' +
       fields::fixed(p.heading_sd_deg, 3) + ',' + opt_int(p.aiding_status) + ',' + opt_int(p.imu_status);
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
