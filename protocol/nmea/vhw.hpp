#pragma once
// VHW: water speed and heading.
//
//   $--VHW,x.x,T,x.x,M,x.x,N,x.x,K*hh
//          1   2 3   4 5   6 7   8
//   1 heading (deg true) 2 'T'  3 heading (deg magnetic) 4 'M'  5 speed through water (knots) 6 'N'
//   7 speed through water (km/h) 8 'K'   (gpsd www/NMEA.adoc)
//
// Real capture: `$SDVHW,231.3,T,229.9,M,6.6,N,12.3,K*71` (gpsd bundg_zeus_9.log).

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Vhw {
  std::string talker = "VW";
  std::optional<double> heading_true_deg;
  std::optional<double> heading_magnetic_deg;
  std::optional<double> stw_kn;
  std::optional<double> stw_kmh;
  friend bool operator==(const Vhw&, const Vhw&) = default;
};

Result<Vhw> parse_vhw(const Sentence& s);
std::string format_vhw(const Vhw& v);

}  // namespace echotwin::protocol
