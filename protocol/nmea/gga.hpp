#pragma once
// GGA: Global Positioning System fix data.
//
//   $--GGA,hhmmss.ss,llll.ll,a,yyyyy.yy,a,x,xx,x.x,x.x,M,x.x,M,x.x,xxxx*hh
//          1         2       3 4        5 6 7  8   9   10 11 12 13  14
//   1 UTC time   2,3 latitude N/S   4,5 longitude E/W   6 quality (0 = no fix)
//   7 satellites in use   8 HDOP   9,10 altitude above mean sea level, M
//   11,12 geoid separation, M   13 age of DGPS data (s)   14 DGPS station id

#include <optional>
#include <string>

#include "core/units.hpp"
#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Gga {
  std::string talker = "GP";
  std::optional<double> utc_time_of_day_s;
  /// The time field was damaged (fields::position_time): the rest is kept, the time is not.
  bool time_unusable = false;
  std::optional<core::GeoPoint> position;
  int quality = 0;
  std::optional<int> satellites;
  std::optional<double> hdop;
  std::optional<double> altitude_m;
  std::optional<double> geoid_separation_m;
  friend bool operator==(const Gga&, const Gga&) = default;
};

Result<Gga> parse_gga(const Sentence& s);
std::string format_gga(const Gga& g);

}  // namespace echotwin::protocol
