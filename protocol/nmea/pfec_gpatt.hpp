#pragma once
// PFEC,GPatt: Furuno satellite compass attitude (SC-30/50/120).
//
//   $PFEC,GPatt,hhh.h,±pp.p,±rr.r*hh
//         1     2     3     4
//   1 "GPatt"   2 heading (deg true)   3 pitch (deg)   4 roll (deg)
//   (Furuno SC-120 manual p. A-6; the checksum exists only from interface version 2.0, so a source
//   of the older version must be configured to allow a missing checksum.)

#include <optional>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct PfecGpatt {
  std::optional<double> heading_deg;
  std::optional<double> pitch_deg;
  std::optional<double> roll_deg;
  friend bool operator==(const PfecGpatt&, const PfecGpatt&) = default;
};

bool is_pfec_gpatt(const Sentence& s);
Result<PfecGpatt> parse_pfec_gpatt(const Sentence& s);
std::string format_pfec_gpatt(const PfecGpatt& p);

}  // namespace echotwin::protocol
