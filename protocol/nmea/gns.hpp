#pragma once
// GNS: GNSS fix data (multi-constellation successor of GGA).
//
//   $--GNS,hhmmss.ss,llll.ll,a,yyyyy.yy,a,c--c,xx,x.x,x.x,x.x,x.x,x.x,a*hh
//          1         2       3 4        5 6    7  8   9   10  11  12  13
//   1 UTC time   2,3 latitude N/S   4,5 longitude E/W   6 mode, one letter per constellation
//   (GPS, GLONASS, Galileo, ...): N no fix, A autonomous, D differential, P precise, R RTK,
//   F float RTK, E estimated, M manual, S simulator   7 satellites in use   8 HDOP
//   9 altitude above mean sea level (m)   10 geoid separation (m)   11 age of differential data (s)
//   12 differential station id   13 navigational status (NMEA 4.1+)
// (gpsd www/NMEA.adoc; reference/nmea-interfaces.md §2.1.)

#include <optional>
#include <string>

#include "core/units.hpp"
#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Gns {
  std::string talker = "GN";
  std::optional<double> utc_time_of_day_s;
  /// The time field was damaged (fields::position_time): the rest is kept, the time is not.
  bool time_unusable = false;
  std::optional<core::GeoPoint> position;
  std::string mode;  ///< "AN", "DD", ...; the fix is valid when any letter is not N
  std::optional<int> satellites;
  std::optional<double> hdop;
  std::optional<double> altitude_m;
  std::optional<double> geoid_separation_m;
  bool valid() const { return mode.find_first_not_of('N') != std::string::npos; }
  friend bool operator==(const Gns&, const Gns&) = default;
};

Result<Gns> parse_gns(const Sentence& s);
std::string format_gns(const Gns& g);

}  // namespace echotwin::protocol
