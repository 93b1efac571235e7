#pragma once
// VTG: course over ground and ground speed.
//
//   NMEA 2.3+   $--VTG,x.x,T,x.x,M,x.x,N,x.x,K,a*hh
//                      1   2 3   4 5   6 7   8 9
//   1 course over ground (deg true) 2 'T'  3 course (deg magnetic) 4 'M'  5 speed (knots) 6 'N'
//   7 speed (km/h) 8 'K'  9 mode indicator (A/D/E/M/S/N; N = not valid), NMEA 2.3+
//
//   Old form    $--VTG,x.x,x.x,x.x,x.x*hh   course true, course magnetic, knots, km/h, no unit
//   letters (pre-NMEA-2.0 talkers; gpsd www/NMEA.adoc "VTG").
//
// Real capture: `$GPVTG,230.5,T,229.1,M,5.6,N,10.4,K,A*19` (gpsd bundg_zeus_9.log).

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Vtg {
  std::string talker = "GP";
  std::optional<double> cog_true_deg;
  std::optional<double> cog_magnetic_deg;
  std::optional<double> sog_kn;
  std::optional<double> sog_kmh;
  std::optional<char> mode;
  bool old_form = false;  ///< parsed from (or to be written in) the letterless form
  bool valid() const { return mode != 'N'; }
  /// Speed over ground in knots, from the knots field, else from km/h.
  std::optional<double> speed_kn() const;
  friend bool operator==(const Vtg&, const Vtg&) = default;
};

Result<Vtg> parse_vtg(const Sentence& s);
std::string format_vtg(const Vtg& v);

}  // namespace echotwin::protocol
