#include "protocol/nmea/dtm.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

namespace {
// A datum code is three to five letters or digits (W84, 999, an IHO code such as "216").
bool datum_code_ok(std::string_view f) {
  if (f.size() > 5) return false;
  for (char c : f)
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) return false;
  return true;
}
}  // namespace

Result<Dtm> parse_dtm(const Sentence& s) {
  if (s.formatter != "DTM") return ParseError::unknown_sentence;
  if (s.field_count < 1) return ParseError::missing_field;
  Dtm d;
  d.talker = std::string(s.talker);
  auto lat = fields::signed_by_letter(s.field(2), s.field(3), 'N', 'S');
  auto lon = fields::signed_by_letter(s.field(4), s.field(5), 'E', 'W');
  auto alt = fields::number(s.field(6));
  if (!lat || !lon || !alt) return ParseError::bad_field;
  if (!datum_code_ok(s.field(0)) || !datum_code_ok(s.field(7)) || s.field(1).size() > 1) return ParseError::bad_field;
  d.local_datum = std::string(s.field(0));
  d.subdivision = std::string(s.field(1));
  d.lat_offset_min = *lat;
  d.lon_offset_min = *lon;
  d.altitude_offset_m = *alt;
  d.reference_datum = std::string(s.field(7));
  return d;
}

std::string datum_warning(const Dtm& d) {
  if (d.wgs84()) return {};
  return "positions are on datum " + d.local_datum + (d.reference_datum.empty() ? "" : " (reference " + d.reference_datum + ")") +
         ", not WGS 84: they are used as they are against the WGS 84 chart";
}

}  // namespace echotwin::protocol
