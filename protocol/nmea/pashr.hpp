#pragma once
// PASHR: heading, roll, pitch and heave (Hemisphere / Ashtech / OxTS / RT300 form).
//
//   $PASHR,hhmmss.sss,hhh.hh,T,rrr.rr,ppp.pp,xxx.xx,a.aaa,b.bbb,c.ccc,d,e*hh
//          1          2      3 4      5      6      7     8     9     10 11
//   1 UTC time   2 heading (deg true)   3 'T'   4 roll (deg)   5 pitch (deg)   6 heave (m)
//   7,8,9 roll, pitch, heading standard deviation (deg)   10 GNSS aiding status   11 IMU status
//   (gpsd www/NMEA.adoc). Real capture:
//   `$PASHR,204132.000,010.51,T,+00.39,-00.79,-00.84,0.151,0.075,0.555,1,0*03` (gpsd rst39.log).
//
// Ashtech also sends `$PASHR,POS,...`, `$PASHR,ATT,...` and others with a word in field 1; those are
// other layouts and are reported as unknown sentences, not misread.

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Pashr {
  std::optional<double> utc_time_of_day_s;
  std::optional<double> heading_deg;
  std::optional<double> roll_deg;
  std::optional<double> pitch_deg;
  std::optional<double> heave_m;
  std::optional<double> roll_sd_deg;
  std::optional<double> pitch_sd_deg;
  std::optional<double> heading_sd_deg;
  std::optional<int> aiding_status;
  std::optional<int> imu_status;
  friend bool operator==(const Pashr&, const Pashr&) = default;
};

/// True for a $PASHR whose first field is a time (the attitude form), not a word.
bool is_pashr_attitude(const Sentence& s);
Result<Pashr> parse_pashr(const Sentence& s);
std::string format_pashr(const Pashr& p);

}  // namespace echotwin::protocol
