#pragma once
// ROT: rate of turn.
//
//   $--ROT,x.x,A*hh
//          1   2
//   1 rate of turn (deg/min), negative = bow turns to port   2 status A valid / V void
//   (gpsd www/NMEA.adoc; Bridge Command sends GPROT, HEROT and TIROT).
//
// Real captures: `$HEROT,0.0,A*2B` (gpsd saab-r4.log), `$APROT,0.013,A*35` (gpsd pypilot.log).

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Rot {
  std::string talker = "HE";
  std::optional<double> rate_deg_per_min;
  bool valid = true;
  friend bool operator==(const Rot&, const Rot&) = default;
};

Result<Rot> parse_rot(const Sentence& s);
std::string format_rot(const Rot& r);

}  // namespace echotwin::protocol
