#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_upper_alnum(char c) { return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); }

}  // namespace

std::uint8_t nmea_checksum(std::string_view body) {
  std::uint8_t x = 0;
  for (char c : body) x ^= static_cast<std::uint8_t>(c);
  return x;
}

Result<Sentence> parse_sentence(std::string_view line, FrameOptions options) {
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.remove_suffix(1);
  while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  if (line.empty()) return ParseError::empty;
  if (line.size() + 2 > max_sentence_chars) return ParseError::too_long;
  if (line[0] != '$' && line[0] != '!') return ParseError::bad_framing;

  // Printable ASCII only; '*' may appear once, as the checksum delimiter.
  std::size_t star = std::string_view::npos;
  for (std::size_t i = 1; i < line.size(); ++i) {
    const char c = line[i];
    if (c < 0x20 || c > 0x7e || c == '$' || c == '!') return ParseError::bad_framing;
    if (c == '*') {
      if (star != std::string_view::npos) return ParseError::bad_framing;
      star = i;
    }
  }

  Sentence s;
  s.start = line[0];
  std::string_view body;
  if (star != std::string_view::npos) {
    if (line.size() - star != 3) return ParseError::bad_framing;
    const int hi = hex_value(line[star + 1]);
    const int lo = hex_value(line[star + 2]);
    if (hi < 0 || lo < 0) return ParseError::bad_framing;
    body = line.substr(1, star - 1);
    if (nmea_checksum(body) != static_cast<std::uint8_t>(hi * 16 + lo)) return ParseError::bad_checksum;
    s.had_checksum = true;
  } else {
    body = line.substr(1);
    if (!options.allow_missing_checksum) return ParseError::missing_checksum;
  }

  const std::size_t comma = body.find(',');
  s.address = body.substr(0, comma);
  // A proprietary address runs to the first comma and may be longer than "P" + maker code:
  // True North's $PTNTHTM (gpsd tnt-revolution.log) has seven characters.
  const std::size_t max_address = !s.address.empty() && s.address[0] == 'P' ? 10 : 6;
  if (s.address.size() < 2 || s.address.size() > max_address) return ParseError::bad_framing;
  for (char c : s.address)
    if (!is_upper_alnum(c)) return ParseError::bad_framing;
  if (s.address[0] == 'P') {
    s.talker = s.address.substr(0, 1);
    s.formatter = s.address.substr(1);
  } else {
    if (s.address.size() != 5) return ParseError::bad_framing;
    s.talker = s.address.substr(0, 2);
    s.formatter = s.address.substr(2);
  }

  if (comma != std::string_view::npos) {
    std::string_view rest = body.substr(comma + 1);
    while (true) {
      if (s.field_count == max_fields) return ParseError::bad_framing;
      const std::size_t next = rest.find(',');
      s.fields[s.field_count++] = rest.substr(0, next);
      if (next == std::string_view::npos) break;
      rest.remove_prefix(next + 1);
    }
  }
  return s;
}

std::string frame_sentence(std::string_view body, char start) {
  static constexpr char hex[] = "0123456789ABCDEF";
  const std::uint8_t cs = nmea_checksum(body);
  std::string out;
  out.reserve(body.size() + 6);
  out.push_back(start);
  out.append(body);
  out.push_back('*');
  out.push_back(hex[cs >> 4]);
  out.push_back(hex[cs & 0x0f]);
  out.append("\r\n");
  return out;
}

}  // namespace echotwin::protocol
