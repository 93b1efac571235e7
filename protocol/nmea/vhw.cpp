#include "protocol/nmea/vhw.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<Vhw> parse_vhw(const Sentence& s) {
  if (s.formatter != "VHW") return ParseError::unknown_sentence;
  if (s.field_count < 8) return ParseError::missing_field;
  if (!fields::marker_ok(s.field(1), "T") || !fields::marker_ok(s.field(3), "M") || !fields::marker_ok(s.field(5), "N") ||
      !fields::marker_ok(s.field(7), "K"))
    return ParseError::bad_field;
  auto ht = fields::number(s.field(0));
  auto hm = fields::number(s.field(2));
  auto kn = fields::number(s.field(4));
  auto kmh = fields::number(s.field(6));
  if (!ht || !hm || !kn || !kmh) return ParseError::bad_field;
  for (const auto& h : {*ht, *hm})
    if (h && (*h < 0.0 || *h > 360.0)) return ParseError::bad_field;
  for (const auto& sp : {*kn, *kmh})
    if (sp && *sp < 0.0) return ParseError::bad_field;
  Vhw v;
  v.talker = std::string(s.talker);
  v.heading_true_deg = *ht;
  v.heading_magnetic_deg = *hm;
  v.stw_kn = *kn;
  v.stw_kmh = *kmh;
  return v;
}

std::string format_vhw(const Vhw& v) {
  return frame_sentence(v.talker + "VHW," + fields::fixed(v.heading_true_deg, 1) + ",T," +
                        fields::fixed(v.heading_magnetic_deg, 1) + ",M," + fields::fixed(v.stw_kn, 1) + ",N," +
                        fields::fixed(v.stw_kmh, 1) + ",K");
}

}  // namespace echotwin::protocol
