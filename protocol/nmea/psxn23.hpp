#pragma once
// PSXN,23: Kongsberg Seatex (Seapath) roll, pitch, heading and heave.
//
//   $PSXN,23,x.x,x.x,x.x,x.x*hh
//         1  2   3   4   5
//   1 message id 23   2 roll (deg), positive port side up   3 pitch (deg), positive bow up
//   4 heading (deg true)   5 heave (m), positive DOWN
//   (layout from Debian python3-nmea2 pynmea2/types/proprietary/sxn.py; sample
//   `$PSXN,23,0.30,-0.97,298.57,0.13*1B`). Our state keeps heave positive up, so the estimator
//   negates this one (see protocol/nmea/observe.cpp).

#include <optional>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Psxn23 {
  std::optional<double> roll_deg;
  std::optional<double> pitch_deg;
  std::optional<double> heading_deg;
  std::optional<double> heave_down_m;
  friend bool operator==(const Psxn23&, const Psxn23&) = default;
};

/// True for a $PSXN sentence with message id 23.
bool is_psxn23(const Sentence& s);
Result<Psxn23> parse_psxn23(const Sentence& s);
std::string format_psxn23(const Psxn23& p);

}  // namespace echotwin::protocol
