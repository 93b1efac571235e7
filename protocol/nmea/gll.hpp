#pragma once
// GLL: geographic position, latitude and longitude.
//
//   $--GLL,llll.ll,a,yyyyy.yy,a,hhmmss.ss,A,a*hh
//          1       2 3        4 5         6 7
//   1,2 latitude N/S   3,4 longitude E/W   5 UTC time   6 status A valid / V void
//   7 mode indicator (NMEA 2.3+): A autonomous, D differential, E estimated, M manual, S simulator,
//     N not valid (gpsd www/NMEA.adoc)
//
// Real capture: `$GPGLL,5251.0093,N,00518.8170,E,094736,A,A*43` (gpsd bundg_zeus_9.log).

#include <optional>
#include <string>

#include "core/units.hpp"
#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Gll {
  std::string talker = "GP";
  std::optional<core::GeoPoint> position;
  std::optional<double> utc_time_of_day_s;
  /// The time field was damaged (fields::position_time): the rest is kept, the time is not.
  bool time_unusable = false;
  bool valid = false;  ///< status A and mode not N
  std::optional<char> mode;
  friend bool operator==(const Gll&, const Gll&) = default;
};

Result<Gll> parse_gll(const Sentence& s);
std::string format_gll(const Gll& g);

}  // namespace echotwin::protocol
