#pragma once
// RMC: recommended minimum specific GNSS data.
//
//   $--RMC,hhmmss.ss,A,llll.ll,a,yyyyy.yy,a,x.x,x.x,xxxxxx,x.x,a,a,a*hh
//          1         2 3       4 5        6 7   8   9      10  11 12 13
//   1 UTC time   2 status A valid / V warning   3,4 latitude   5,6 longitude
//   7 speed over ground (knots)   8 course over ground (degrees true)   9 date ddmmyy
//   10,11 magnetic variation E/W   12 mode indicator (NMEA 2.3+)   13 navigational status (4.1+)
//
// Bridge Command writes the date as YYYYMMDD (bridgecommand/bc src/NMEA.cpp); both are accepted.

#include <optional>
#include <string>

#include "core/units.hpp"
#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct CalendarDate {
  int year = 1970;
  int month = 1;
  int day = 1;
  friend bool operator==(const CalendarDate&, const CalendarDate&) = default;
};

struct Rmc {
  std::string talker = "GP";
  std::optional<double> utc_time_of_day_s;
  /// The time field was damaged (fields::position_time): the rest is kept, the time is not.
  bool time_unusable = false;
  bool valid = false;  ///< status A
  std::optional<core::GeoPoint> position;
  std::optional<double> sog_kn;
  std::optional<double> cog_deg;
  std::optional<CalendarDate> date;
  std::optional<double> magnetic_variation_deg;  ///< east positive
  std::optional<char> mode;
  friend bool operator==(const Rmc&, const Rmc&) = default;
};

Result<Rmc> parse_rmc(const Sentence& s);
std::string format_rmc(const Rmc& r);

/// Seconds since the Unix epoch (UTC) of a calendar date and a time of day.
double utc_epoch_s(const CalendarDate& d, double time_of_day_s);
/// The calendar date and time of day of a Unix epoch time (UTC).
CalendarDate utc_date_of(double t_s);

}  // namespace echotwin::protocol
