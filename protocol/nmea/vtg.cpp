#include "protocol/nmea/vtg.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

namespace {
constexpr double km_per_nautical_mile = 1.852;
}

std::optional<double> Vtg::speed_kn() const {
  if (sog_kn) return sog_kn;
  if (sog_kmh) return *sog_kmh / km_per_nautical_mile;
  return std::nullopt;
}

Result<Vtg> parse_vtg(const Sentence& s) {
  if (s.formatter != "VTG") return ParseError::unknown_sentence;
  Vtg v;
  v.talker = std::string(s.talker);
  // The new form has the letter T in field 2; the old form has a number (or nothing) there and
  // only four fields.
  const bool new_form = s.field(1) == "T" || s.field_count >= 8;
  if (new_form) {
    if (s.field_count < 8) return ParseError::missing_field;
    if (!fields::marker_ok(s.field(1), "T") || !fields::marker_ok(s.field(3), "M") ||
        !fields::marker_ok(s.field(5), "N") || !fields::marker_ok(s.field(7), "K"))
      return ParseError::bad_field;
    auto ct = fields::number(s.field(0));
    auto cm = fields::number(s.field(2));
    auto kn = fields::number(s.field(4));
    auto kmh = fields::number(s.field(6));
    auto m = fields::character(s.field(8));
    if (!ct || !cm || !kn || !kmh || !m) return ParseError::bad_field;
    v.cog_true_deg = *ct;
    v.cog_magnetic_deg = *cm;
    v.sog_kn = *kn;
    v.sog_kmh = *kmh;
    v.mode = *m;
  } else {
    if (s.field_count < 4) return ParseError::missing_field;
    auto ct = fields::number(s.field(0));
    auto cm = fields::number(s.field(1));
    auto kn = fields::number(s.field(2));
    auto kmh = fields::number(s.field(3));
    if (!ct || !cm || !kn || !kmh) return ParseError::bad_field;
    v.cog_true_deg = *ct;
    v.cog_magnetic_deg = *cm;
    v.sog_kn = *kn;
    v.sog_kmh = *kmh;
    v.old_form = true;
  }
  for (const auto& c : {v.cog_true_deg, v.cog_magnetic_deg})
    if (c && (*c < 0.0 || *c > 360.0)) return ParseError::bad_field;
  for (const auto& sp : {v.sog_kn, v.sog_kmh})
    if (sp && *sp < 0.0) return ParseError::bad_field;
  return v;
}

std::string format_vtg(const Vtg& v) {
  std::string b = v.talker + "VTG,";
  if (v.old_form) {
    b += fields::fixed(v.cog_true_deg, 1) + ',' + fields::fixed(v.cog_magnetic_deg, 1) + ',' + fields::fixed(v.sog_kn, 1) +
         ',' + fields::fixed(v.sog_kmh, 1);
  } else {
    b += fields::fixed(v.cog_true_deg, 1) + ",T," + fields::fixed(v.cog_magnetic_deg, 1) + ",M," +
         fields::fixed(v.sog_kn, 1) + ",N," + fields::fixed(v.sog_kmh, 1) + ",K,";
    if (v.mode) b += *v.mode;
  }
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
