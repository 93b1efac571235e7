#include "protocol/nmea/dbt.hpp"

#include "core/units.hpp"
#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

Result<DepthUnits> parse_depth_units(const Sentence& s) {
  if (s.formatter != "DBT" && s.formatter != "DBS" && s.formatter != "DBK") return ParseError::unknown_sentence;
  if (s.field_count < 6) return ParseError::missing_field;
  auto ft = fields::number(s.field(0));
  auto m = fields::number(s.field(2));
  auto fa = fields::number(s.field(4));
  if (!ft || !m || !fa) return ParseError::bad_field;
  if ((*ft && s.field(1) != "f") || (*m && s.field(3) != "M") || (*fa && s.field(5) != "F")) return ParseError::bad_field;
  if ((*ft && **ft < 0) || (*m && **m < 0) || (*fa && **fa < 0)) return ParseError::bad_field;
  DepthUnits d;
  d.talker = std::string(s.talker);
  d.formatter = std::string(s.formatter);
  d.depth_ft = *ft;
  d.depth_fathoms = *fa;
  if (*m) d.depth_m = *m;
  else if (*ft) d.depth_m = **ft * core::metres_per_foot;
  else if (*fa) d.depth_m = **fa * core::metres_per_fathom;
  return d;
}

std::string format_depth_units(std::string_view talker, std::string_view formatter, std::optional<double> depth_m) {
  std::string b;
  b.append(talker).append(formatter).push_back(',');
  if (depth_m) {
    b += fields::fixed(core::metres_to_feet(*depth_m), 2) + ",f," + fields::fixed(*depth_m, 2) + ",M," +
         fields::fixed(core::metres_to_fathoms(*depth_m), 2) + ",F";
  } else {
    b += ",f,,M,,F";
  }
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
