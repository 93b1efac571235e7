#pragma once
// Decoded sentence -> its fields as JSON, each with its unit in its name (`echotwin nmea decode`).
// One overload per type of Decoded; a new sentence declares its own in its header. nlohmann/json
// is header-only, so echotwin_protocol still links nothing.

#include <nlohmann/json.hpp>

#include "protocol/nmea/decode.hpp"

namespace echotwin::protocol {

/// The decoded fields: {"lat_deg": ..., "utc_time_of_day_s": ...}; an absent field is null.
nlohmann::json fields_of(const Decoded& d);

nlohmann::json describe(const Gga& v);
nlohmann::json describe(const Rmc& v);
nlohmann::json describe(const Gll& v);
nlohmann::json describe(const Gns& v);
nlohmann::json describe(const Hdt& v);
nlohmann::json describe(const Hdg& v);
nlohmann::json describe(const Ths& v);
nlohmann::json describe(const Vtg& v);
nlohmann::json describe(const Vhw& v);
nlohmann::json describe(const Rot& v);
nlohmann::json describe(const Zda& v);
nlohmann::json describe(const Xdr& v);
nlohmann::json describe(const Psxn23& v);
nlohmann::json describe(const Pashr& v);
nlohmann::json describe(const PfecGpatt& v);
nlohmann::json describe(const Hrm& v);
nlohmann::json describe(const Dpt& v);
nlohmann::json describe(const DepthUnits& v);
nlohmann::json describe(const Alr& v);
nlohmann::json describe(const Hbt& v);
nlohmann::json describe(const Dtm& v);
nlohmann::json describe(const Ignored& v);

}  // namespace echotwin::protocol
