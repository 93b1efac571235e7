#pragma once
// DPT: depth.
//
//   $--DPT,x.x,x.x,x.x*hh
//          1   2   3
//   1 water depth relative to the transducer (m)
//   2 offset from the transducer (m): positive = transducer to waterline (depth below surface is
//     1 + 2), negative = transducer to keel (depth below keel is 1 + 2). IEC 61162-1 asks for the
//     keel form; a negative offset is valid (marnav refuses it; we do not).
//   3 maximum range scale in use (m), NMEA 3.0 and later; two-field DPT from older talkers is accepted.
//
// With no valid depth, field 1 is empty, never a stale number.

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Dpt {
  std::string talker = "SD";
  std::optional<double> depth_below_transducer_m;
  std::optional<double> offset_m;
  std::optional<double> range_m;
  friend bool operator==(const Dpt&, const Dpt&) = default;
};

Result<Dpt> parse_dpt(const Sentence& s);
/// Depth and offset with two decimals (cm), range scale with none.
std::string format_dpt(const Dpt& d);

}  // namespace echotwin::protocol
