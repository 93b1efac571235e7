#pragma once
// One entry point for every sentence echotwin decodes (DESIGN §5.4 input, §5.3 output): picks the
// sentence file by formatter (or proprietary address) and returns the decoded value.

#include <string_view>
#include <variant>

#include "protocol/nmea/alr.hpp"
#include "protocol/nmea/dbt.hpp"
#include "protocol/nmea/dpt.hpp"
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

using Decoded = std::variant<Gga, Rmc, Gll, Gns, Hdt, Hdg, Ths, Vtg, Vhw, Rot, Zda, Xdr, Psxn23, Pashr, PfecGpatt, Hrm, Dpt,
                             DepthUnits, Alr, Hbt>;

/// Decodes a framed sentence; ParseError::unknown_sentence for one we do not decode.
Result<Decoded> decode_sentence(const Sentence& s);

/// The short name of what was decoded: "GGA", ..., "DBS" (from DepthUnits), "PSXN23", "PASHR",
/// "PFEC_GPATT".
std::string_view decoded_kind(const Decoded& d);

/// The name of the Decoded alternative with this index (variant order); DepthUnits is "DBT_DBS_DBK".
std::string_view decoded_index_name(std::size_t index);

/// The name an unknown sentence is counted under: the formatter ("MWV"), or for proprietary
/// sentences the address ("PTNTHTM", or "PFEC,GPtps" style: address plus first field).
std::string unknown_kind(const Sentence& s);

}  // namespace echotwin::protocol
