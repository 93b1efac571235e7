#pragma once
// One entry point for every sentence echotwin decodes (DESIGN §5.4 input, §5.3 output): picks the
// sentence's row in the registry (protocol/nmea/registry.hpp) by formatter (or proprietary
// address) and returns the decoded value.

#include <string_view>
#include <variant>

#include "protocol/nmea/alr.hpp"
#include "protocol/nmea/dbt.hpp"
#include "protocol/nmea/dpt.hpp"
#include "protocol/nmea/dtm.hpp"
#include "protocol/nmea/gga.hpp"
#include "protocol/nmea/gll.hpp"
#include "protocol/nmea/gns.hpp"
#include "protocol/nmea/hbt.hpp"
#include "protocol/nmea/hdg.hpp"
#include "protocol/nmea/hdt.hpp"
#include "protocol/nmea/hrm.hpp"
#include "protocol/nmea/pashr.hpp"
#include "protocol/nmea/pfec_gpatt.hpp"
#include "protocol/nmea/psxn23.hpp"
#include "protocol/nmea/rmc.hpp"
#include "protocol/nmea/rot.hpp"
#include "protocol/nmea/sentence.hpp"
#include "protocol/nmea/ths.hpp"
#include "protocol/nmea/vhw.hpp"
#include "protocol/nmea/vtg.hpp"
#include "protocol/nmea/xdr.hpp"
#include "protocol/nmea/zda.hpp"

namespace echotwin::protocol {

/// A sentence kind that is well formed and known but carries nothing for a sounder (engine
/// telegraphs, rudder, radar targets, AIS, routes): counted as ignored, neither taken nor refused.
struct Ignored {
  std::string_view kind;  ///< the registry row's name, e.g. "RPM" (static storage)
  friend bool operator==(const Ignored&, const Ignored&) = default;
};

/// Every value a registry row decodes to. A new sentence adds its type here and one row in
/// protocol/nmea/registry.cpp.
using Decoded = std::variant<Gga, Rmc, Gll, Gns, Hdt, Hdg, Ths, Vtg, Vhw, Rot, Zda, Xdr, Psxn23, Pashr, PfecGpatt, Hrm, Dpt,
                             DepthUnits, Alr, Hbt, Dtm, Ignored>;

/// Decodes a framed sentence; ParseError::unknown_sentence for one without a row. A row of an
/// ignored kind gives Ignored.
Result<Decoded> decode_sentence(const Sentence& s);

/// The short name of what was decoded: its row's name: "GGA", ..., "DBS" (from DepthUnits),
/// "PSXN23", "PASHR", "PFEC_GPATT", "RPM" (an Ignored).
std::string_view decoded_kind(const Decoded& d);

/// The name of the Decoded alternative with this index (variant order): the names of its rows
/// joined by '_' (DepthUnits is "DBT_DBS_DBK"), "ignored" for Ignored.
std::string_view decoded_index_name(std::size_t index);

/// The position sentence's time field was damaged while the rest of it was sound (Bridge Command
/// 5.10.1 sends `$GPRMC,.00,A,...` and `$GPGGA,.00,...`): the position is kept, the time is not
/// used (the estimator takes the receive time).
bool time_unusable(const Decoded& d);

/// The name an unknown sentence is counted under: the formatter ("MWV"), or for proprietary
/// sentences the address ("PTNTHTM", or "PFEC,GPtps" style: address plus first field).
std::string unknown_kind(const Sentence& s);

}  // namespace echotwin::protocol
