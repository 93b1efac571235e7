#pragma once
// ZDA: time and date.
//
//   $--ZDA,hhmmss.ss,xx,xx,xxxx,xx,xx*hh
//          1         2  3  4    5  6
//   1 UTC time   2 day   3 month   4 year (four digits)   5 local zone hours (-13..13)
//   6 local zone minutes   (gpsd www/NMEA.adoc)
//
// Real capture: `$GPZDA,094737,20,08,2018,-01,00*6B` (gpsd bundg_zeus_9.log).

#include <optional>
#include <string>

#include "protocol/nmea/rmc.hpp"
#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Zda {
  std::string talker = "GP";
  std::optional<double> utc_time_of_day_s;
  std::optional<CalendarDate> date;
  std::optional<int> zone_hours;
  std::optional<int> zone_minutes;
  /// Seconds since the Unix epoch, when both time and date are present.
  std::optional<double> utc_epoch_s() const;
  friend bool operator==(const Zda&, const Zda&) = default;
};

Result<Zda> parse_zda(const Sentence& s);
std::string format_zda(const Zda& z);

}  // namespace echotwin::protocol
