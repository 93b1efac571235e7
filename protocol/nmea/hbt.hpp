#pragma once
// HBT: heartbeat supervision sentence.
//
//   $--HBT,x.x,A,x*hh
//          1   2 3
//   1 configured repeat interval (s)   2 equipment status: A normal / V not normal
//   3 sequential sentence identifier 0-9   (FE-800 manual p. AP-3: sent every 50 s)

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Hbt {
  std::string talker = "SD";
  std::optional<double> interval_s;
  bool normal = true;
  int sequence = 0;  ///< 0-9
  friend bool operator==(const Hbt&, const Hbt&) = default;
};

Result<Hbt> parse_hbt(const Sentence& s);
std::string format_hbt(const Hbt& h);

}  // namespace echotwin::protocol
