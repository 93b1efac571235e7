#include "protocol/nmea/tag_block.hpp"

#include <charconv>
#include <cmath>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parse_count(std::string_view v, long long& out) {
  if (v.empty() || v.size() > 18) return false;
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return ec == std::errc{} && p == v.data() + v.size() && out >= 0;
}

}  // namespace

Result<TagBlock> parse_tag_block(std::string_view inner) {
  const std::size_t star = inner.rfind('*');
  if (star == std::string_view::npos) return ParseError::bad_tag_block;
  const std::string_view hex = inner.substr(star + 1);
  if (hex.empty() || hex.size() > 2) return ParseError::bad_tag_block;
  int cs = 0;
  for (char c : hex) {
    const int h = hex_value(c);
    if (h < 0) return ParseError::bad_tag_block;
    cs = cs * 16 + h;
  }
  const std::string_view body = inner.substr(0, star);
  for (char c : body)
    if (c < 0x20 || c > 0x7e || c == '\\' || c == '*' || c == '$' || c == '!') return ParseError::bad_tag_block;
  if (nmea_checksum(body) != cs) return ParseError::bad_tag_checksum;

  TagBlock t;
  std::string_view rest = body;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    if (item.size() < 2 || item[1] != ':') return ParseError::bad_tag_block;
    const std::string_view v = item.substr(2);
    switch (item[0]) {
      case 'c': {
        long long n = 0;
        if (!parse_count(v, n)) return ParseError::bad_tag_block;
        t.unix_time_s = v.size() <= 12 ? static_cast<double>(n) : static_cast<double>(n) / 1000.0;
        break;
      }
      case 'n': {
        long long n = 0;
        if (!parse_count(v, n)) return ParseError::bad_tag_block;
        t.line_count = n;
        break;
      }
      case 'r': {
        long long n = 0;
        if (!parse_count(v, n)) return ParseError::bad_tag_block;
        t.relative_time = n;
        break;
      }
      case 's': t.source = v; break;
      case 'd': t.destination = v; break;
      case 'g': t.group = v; break;
      case 't': t.text = v; break;
      default: return ParseError::bad_tag_block;  // no other codes are defined in NMEA 0183 v4.10
    }
  }
  return t;
}

std::string format_tag_block(const TagBlock& t) {
  std::string body;
  auto add = [&](char code, std::string_view v) {
    if (!body.empty()) body += ',';
    body += code;
    body += ':';
    body.append(v);
  };
  if (!t.source.empty()) add('s', t.source);
  if (!t.destination.empty()) add('d', t.destination);
  if (!t.group.empty()) add('g', t.group);
  if (t.line_count) add('n', std::to_string(*t.line_count));
  if (t.relative_time) add('r', std::to_string(*t.relative_time));
  if (t.unix_time_s) add('c', std::to_string(static_cast<long long>(std::floor(*t.unix_time_s))));
  if (!t.text.empty()) add('t', t.text);
  static constexpr char hex[] = "0123456789ABCDEF";
  const auto cs = nmea_checksum(body);
  std::string out = "\\" + body + "*";
  out += hex[cs >> 4];
  out += hex[cs & 0x0f];
  out += '\\';
  return out;
}

}  // namespace echotwin::protocol
