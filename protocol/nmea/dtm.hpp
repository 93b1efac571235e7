#pragma once
// DTM: datum reference. Names the datum the positions of the talker's other sentences are on.
//
//   $--DTM,ccc,a,x.x,a,x.x,a,x.x,ccc*hh
//          1   2 3   4 5   6 7   8
//   1 local datum code (W84 WGS 84, W72 WGS 72, S85 SGS 85, P90 PE 90, 999 user defined, or an
//     IHO datum code)   2 local datum subdivision code   3,4 latitude offset (minutes) N/S
//   5,6 longitude offset (minutes) E/W   7 altitude offset (m)   8 reference datum code
//
// Bridge Command sends `$RADTM,W84,,,,,,,` (empty reference): its positions are WGS 84.

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Dtm {
  std::string talker = "GP";
  std::string local_datum;      ///< field 1, e.g. "W84"; empty when not sent
  std::string subdivision;      ///< field 2
  std::optional<double> lat_offset_min;   ///< north positive (minutes of arc)
  std::optional<double> lon_offset_min;   ///< east positive (minutes of arc)
  std::optional<double> altitude_offset_m;
  std::string reference_datum;  ///< field 8, e.g. "W84"; empty when not sent

  /// The positions are on WGS 84 (the datum of every chart echotwin reads): the local datum is
  /// W84, or none is named.
  bool wgs84() const { return local_datum.empty() || local_datum == "W84"; }
  friend bool operator==(const Dtm&, const Dtm&) = default;
};

Result<Dtm> parse_dtm(const Sentence& s);

/// Why the positions that follow this DTM do not fit a WGS 84 chart, for /api/state and `echotwin
/// nmea`; empty when they do. echotwin does not shift positions between datums (the offsets'
/// sense varies between talkers), it says so.
std::string datum_warning(const Dtm& d);

}  // namespace echotwin::protocol
