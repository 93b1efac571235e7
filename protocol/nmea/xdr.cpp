#include "protocol/nmea/xdr.hpp"

#include "protocol/nmea/fields.hpp"

namespace echotwin::protocol {

XdrAttitude xdr_attitude(const XdrMeasurement& m) {
  if (m.type != 'A' || m.unit != "D") return XdrAttitude::none;
  if (m.name == "ROLL" || m.name == "HEEL") return XdrAttitude::roll;
  if (m.name == "PITCH" || m.name == "PTCH" || m.name == "TRIM") return XdrAttitude::pitch;
  return XdrAttitude::none;
}

Result<Xdr> parse_xdr(const Sentence& s) {
  if (s.formatter != "XDR") return ParseError::unknown_sentence;
  if (s.field_count < 4) return ParseError::missing_field;
  if (s.field_count % 4 != 0) return ParseError::bad_field;
  Xdr x;
  x.talker = std::string(s.talker);
  for (std::size_t i = 0; i + 3 < s.field_count; i += 4) {
    XdrMeasurement m;
    const std::string_view type = s.field(i);
    if (type.size() != 1) return ParseError::bad_field;
    auto v = fields::number(s.field(i + 1));
    if (!v) return ParseError::bad_field;
    if (s.field(i + 2).size() > 1) return ParseError::bad_field;
    m.type = type[0];
    m.value = *v;
    m.unit = std::string(s.field(i + 2));
    m.name = std::string(s.field(i + 3));
    // An angle in degrees outside a full turn is not an attitude; refuse it rather than feed it on.
    if (xdr_attitude(m) != XdrAttitude::none && m.value && (*m.value < -180.0 || *m.value > 360.0))
      return ParseError::bad_field;
    x.measurements[x.count++] = std::move(m);
  }
  return x;
}

std::string format_xdr(const Xdr& x) {
  std::string b = x.talker + "XDR";
  for (std::size_t i = 0; i < x.count; ++i) {
    const auto& m = x.measurements[i];
    b += ',';
    b += m.type;
    b += ',' + fields::fixed(m.value, 2) + ',' + m.unit + ',' + m.name;
  }
  return frame_sentence(b);
}

}  // namespace echotwin::protocol
