#pragma once
// HDG: heading, deviation and variation (magnetic sensor).
//
//   $--HDG,x.x,x.x,a,x.x,a*hh
//          1   2   3 4   5
//   1 magnetic sensor heading (deg)   2,3 magnetic deviation (deg) E/W   4,5 magnetic variation
//   (deg) E/W. True heading = sensor heading + deviation + variation, east positive
//   (IEC 61162-1 note on HDG, as quoted in gpsd www/NMEA.adoc).
//
// Real capture: `$SDHDG,229.8,,,1.3,E*36` (B&G Zeus², gpsd bundg_zeus_9.log): no deviation.

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Hdg {
  std::string talker = "HC";
  std::optional<double> magnetic_heading_deg;
  std::optional<double> deviation_deg;  ///< east positive
  std::optional<double> variation_deg;  ///< east positive
  /// True heading, when the sentence carries a heading and a variation (no deviation = 0).
  std::optional<double> true_heading_deg() const;
  friend bool operator==(const Hdg&, const Hdg&) = default;
};

Result<Hdg> parse_hdg(const Sentence& s);
std::string format_hdg(const Hdg& h);

}  // namespace echotwin::protocol
