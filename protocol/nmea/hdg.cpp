#include "protocol/nmea/hdg.hpp"

#include <cmath>

#include "core/units.hpp"
#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

std::optional<double> Hdg::true_heading_deg() const {
  if (!magnetic_heading_deg || !variation_deg) return std::nullopt;
  return core::wrap_360_deg(*magnetic_heading_deg + deviation_deg.value_or(0.0) + *variation_deg);
}

Result<Hdg> parse_hdg(const Sentence& s) {
  if (s.formatter != "HDG") return ParseError::unknown_sentence;
  if (s.field_count < 5) return ParseError::missing_field;
  auto h = fields::number(s.field(0));
  auto dev = fields::signed_by_letter(s.field(1), s.field(2), 'E', 'W');
  auto var = fields::signed_by_letter(s.field(3), s.field(4), 'E', 'W');
  if (!h || !dev || !var) return ParseError::bad_field;
  if (*h && (**h < 0.0 || **h > 360.0)) return ParseError::bad_field;
  if ((*dev && std::abs(**dev) > 180.0) || (*var && std::abs(**var) > 180.0)) return ParseError::bad_field;
  Hdg out;
  out.talker = std::string(s.talker);
  out.magnetic_heading_deg = *h;
  out.deviation_deg = *dev;
  out.variation_deg = *var;
  return out;
}

std::string format_hdg(const Hdg& h) {
  auto lettered = [](const std::optional<double>& v) {
    if (!v) return std::string(",");
    return fields::fixed(std::abs(*v), 1) + (*v < 0 ? ",W" : ",E");
  };
  return frame_sentence(h.talker + "HDG," + fields::fixed(h.magnetic_heading_deg, 1) + ',' + lettered(h.deviation_deg) +
                        ',' + lettered(h.variation_deg));
}

}  // namespace echotwin::protocol
