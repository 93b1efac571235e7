#pragma once
// DBT, DBS, DBK: depth below transducer / surface / keel, in three units.
//
//   $--DBT,x.x,f,x.x,M,x.x,F*hh     (DBS and DBK have the same layout)
//          1   2 3   4 5   6
//   1 depth (feet) 2 'f'   3 depth (metres) 4 'M'   5 depth (fathoms) 6 'F'
//
// Real talkers fill only some slots (`$SDDBT,,f,22.5,M,,F`, gpsd's notes): any filled slot gives the
// depth in metres, preferring metres, then feet, then fathoms. 1 ft = 0.3048 m, 1 fathom = 1.8288 m.

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

/// One of the three depth-in-three-units sentences; `formatter` says which reference it carries.
struct DepthUnits {
  std::string talker = "SD";
  std::string formatter = "DBT";  ///< "DBT" (below transducer), "DBS" (surface) or "DBK" (keel)
  std::optional<double> depth_m;  ///< the depth in metres, from whichever slot was filled
  std::optional<double> depth_ft;
  std::optional<double> depth_fathoms;
  friend bool operator==(const DepthUnits&, const DepthUnits&) = default;
};

/// Parses DBT, DBS or DBK.
Result<DepthUnits> parse_depth_units(const Sentence& s);
/// Formats a depth in metres (or blank fields when absent) in all three units, two decimals.
std::string format_depth_units(std::string_view talker, std::string_view formatter, std::optional<double> depth_m);

}  // namespace echotwin::protocol
