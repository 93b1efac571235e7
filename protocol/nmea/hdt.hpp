#pragma once
// HDT: heading, true.
//
//   $--HDT,x.x,T*hh
//          1   2
//   1 heading (degrees true)   2 'T'
//
// Talkers HE (gyro), GP, IN, HN and others all send it; Bridge Command sends both HEHDT and GPHDT.

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Hdt {
  std::string talker = "HE";
  std::optional<double> heading_deg;
  friend bool operator==(const Hdt&, const Hdt&) = default;
};

Result<Hdt> parse_hdt(const Sentence& s);
std::string format_hdt(const Hdt& h);

}  // namespace echotwin::protocol
