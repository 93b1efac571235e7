#pragma once
// HRM: heel angle, roll period and roll amplitude (IEC 61162-1 Ed. 5).
//
//   $--HRM,x.x,x.x,x.x,x.x,A,x.x,x.x,hhmmss.ss,xx,xx*hh
//          1   2   3   4   5 6   7   8         9  10
//   1 actual heel angle (deg), + starboard down / - port down   2 roll period (s)
//   3 roll amplitude, port side (deg)   4 roll amplitude, starboard side (deg)   5 status A/V
//   6 roll peak hold, port (deg)   7 roll peak hold, starboard (deg)   8 peak hold reset time (UTC)
//   9 reset day   10 reset month
// Layout from a third-party C parser (nmea_attitude.c, example
// `$HEHRM,12.5,5.2,15.3,13.7,A,16.8,15.1,121519,23,03`); NOT checked against the standard text
// (reference/nmea-interfaces.md §2.2, open question 5).

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Hrm {
  std::string talker = "HE";
  std::optional<double> heel_deg;
  std::optional<double> roll_period_s;
  std::optional<double> amplitude_port_deg;
  std::optional<double> amplitude_starboard_deg;
  bool valid = false;
  std::optional<double> peak_port_deg;
  std::optional<double> peak_starboard_deg;
  std::optional<double> reset_time_of_day_s;
  std::optional<int> reset_day;
  std::optional<int> reset_month;
  friend bool operator==(const Hrm&, const Hrm&) = default;
};

Result<Hrm> parse_hrm(const Sentence& s);
std::string format_hrm(const Hrm& h);

}  // namespace echotwin::protocol
