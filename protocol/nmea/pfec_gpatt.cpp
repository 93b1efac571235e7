#include "protocol/nmea/pfec_gpatt.hpp"

#include <cmath>

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

bool is_pfec_gpatt(const Sentence& s) { return s.address == "PFEC" && s.field(0) == "GPatt"; }

Result<PfecGpatt> parse_pfec_gpatt(const Sentence& s) {
  if (!is_pfec_gpatt(s)) return ParseError::unknown_sentence;
  if (s.field_count < 4) return ParseError::missing_field;
  auto h = fields::number(s.field(1));
  auto p = fields::number(s.field(2));
  auto r = fields::number(s.field(3));
  if (!h || !p || !r) return ParseError::bad_field;
  if ((*h && (**h < 0.0 || **h > 360.0)) || (*p && std::abs(**p) > 90.0) || (*r && std::abs(**r) > 180.0))
    return ParseError::bad_field;
  return PfecGpatt{*h, *p, *r};
}

std::string format_pfec_gpatt(const PfecGpatt& p) {
  auto sgn = [](const std::optional<double>& v) {
    if (!v) return std::string();
    const std::string t = fields::fixed(*v, 1);
    return t[0] == '-' ? t : "+" + t;
  };
  return frame_sentence("PFEC,GPatt," + fields::fixed(p.heading_deg, 1) + ',' + sgn(p.pitch_deg) + ',' + sgn(p.roll_deg));
}

}  // namespace echotwin::protocol
