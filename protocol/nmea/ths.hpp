#pragma once
// THS: true heading and status (the IEC 61162-1 successor of HDT).
//
//   $--THS,x.x,a*hh
//          1   2
//   1 heading (degrees true)   2 mode: A autonomous, E estimated (dead reckoning), M manual input,
//   S simulator, V data not valid (gpsd drivers/driver_nmea0183.c processTHS)
//
// Real capture: `$GNTHS,244.28,A*11` (gpsd skytraq-PX1172RH_DS.log).

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Ths {
  std::string talker = "HE";
  std::optional<double> heading_deg;
  char mode = 'A';
  bool valid() const { return mode != 'V'; }
  friend bool operator==(const Ths&, const Ths&) = default;
};

Result<Ths> parse_ths(const Sentence& s);
std::string format_ths(const Ths& t);

}  // namespace echotwin::protocol
