#include "protocol/nmea/record_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "protocol/nmea/datagram.hpp"

namespace echotwin::protocol {

namespace {

constexpr std::string_view header_prefix = "#@ ";

bool printable_line(std::string_view l) {
  if (l.empty() || l.front() == '#') return false;
  for (char c : l)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) return false;
  return true;
}

/// The datagram's lines when it is N >= 1 printable lines each ended by CR LF, else nullopt.
std::optional<std::vector<std::string_view>> text_lines(std::string_view b) {
  std::vector<std::string_view> out;
  if (b.empty()) return std::nullopt;
  while (!b.empty()) {
    const auto end = b.find("\r\n");
    if (end == std::string_view::npos) return std::nullopt;
    const auto l = b.substr(0, end);
    if (!printable_line(l)) return std::nullopt;
    out.push_back(l);
    b.remove_prefix(end + 2);
  }
  return out;
}

std::string hex_of(std::string_view b) {
  static constexpr char digits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * b.size());
  for (unsigned char c : b) {
    out.push_back(digits[c >> 4]);
    out.push_back(digits[c & 15]);
  }
  return out;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string format_time(double t_s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t_s);
  return buf;
}

}  // namespace

std::string format_record_header(std::string_view words) {
  std::string s = "#";
  s += record_schema;
  if (!words.empty()) s.append(" ").append(words);
  return s + "\n";
}

std::string format_record(const RecordedDatagram& d) {
  std::string_view body = d.bytes;
  const bool iec450 = body.substr(0, iec450_header.size()) == iec450_header;
  if (iec450) body.remove_prefix(iec450_header.size());
  const auto lines = text_lines(body);
  std::string head(header_prefix);
  if (d.receive_t_s) head += "t=" + format_time(*d.receive_t_s) + " ";
  if (!d.source.empty()) head += "src=" + d.source + " ";
  if (!d.destination.empty()) head += "dst=" + d.destination + " ";
  if (!lines) return head + "hex=" + hex_of(d.bytes) + "\n";
  std::string out;
  // Without time, source or -450 header, a single line needs no header: a plain log line.
  if (d.receive_t_s || !d.source.empty() || !d.destination.empty() || iec450 || lines->size() > 1)
    out = head + "lines=" + std::to_string(lines->size()) + (iec450 ? " iec450" : "") + "\n";
  for (const auto l : *lines) out.append(l).append("\n");
  return out;
}

core::Result<std::vector<RecordedDatagram>, RecordFileError> parse_record_file(std::string_view text) {
  std::vector<std::string_view> lines;
  while (!text.empty()) {
    const auto end = text.find('\n');
    auto l = text.substr(0, end);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back(l);
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  std::vector<RecordedDatagram> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto l = lines[i];
    const std::size_t no = i + 1;
    const auto fail = [no](std::string reason) { return RecordFileError{no, std::move(reason)}; };
    if (l.empty()) continue;
    if (l.substr(0, header_prefix.size()) != header_prefix) {
      if (l.front() == '#') continue;  // a comment (also "#echotwin.record/1 ...")
      RecordedDatagram d;
      d.bytes = std::string(l) + "\r\n";
      d.line = no;
      out.push_back(std::move(d));
      continue;
    }
    RecordedDatagram d;
    d.line = no;
    std::optional<std::size_t> count;
    std::optional<std::string> hex;
    bool iec450 = false;
    std::string_view rest = l.substr(header_prefix.size());
    while (!rest.empty()) {
      const auto sp = rest.find(' ');
      const auto word = rest.substr(0, sp);
      rest = sp == std::string_view::npos ? std::string_view{} : rest.substr(sp + 1);
      if (word.empty()) continue;
      const auto eq = word.find('=');
      const auto key = word.substr(0, eq);
      const auto value = eq == std::string_view::npos ? std::string_view{} : word.substr(eq + 1);
      if (eq == std::string_view::npos) {
        if (word != "iec450") return fail("unknown word '" + std::string(word) + "' in a #@ header");
        iec450 = true;
      } else if (key == "t") {
        double t = 0.0;
        const auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), t, std::chars_format::fixed);
        if (ec != std::errc() || p != value.data() + value.size() || !std::isfinite(t))
          return fail("t='" + std::string(value) + "' is not a time in seconds");
        d.receive_t_s = t;
      } else if (key == "src") {
        d.source = std::string(value);
      } else if (key == "dst") {
        d.destination = std::string(value);
      } else if (key == "lines") {
        std::size_t n = 0;
        const auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
        if (ec != std::errc() || p != value.data() + value.size() || n == 0)
          return fail("lines='" + std::string(value) + "' is not a count of 1 or more");
        count = n;
      } else if (key == "hex") {
        if (value.size() % 2 != 0) return fail("hex= has an odd number of digits");
        std::string b;
        b.reserve(value.size() / 2);
        for (std::size_t k = 0; k < value.size(); k += 2) {
          const int hi = hex_digit(value[k]), lo = hex_digit(value[k + 1]);
          if (hi < 0 || lo < 0) return fail("hex= holds '" + std::string(value.substr(k, 2)) + "', not hex digits");
          b.push_back(static_cast<char>(hi * 16 + lo));
        }
        hex = std::move(b);
      } else {
        return fail("unknown key '" + std::string(key) + "' in a #@ header");
      }
    }
    if (count.has_value() == hex.has_value()) return fail("a #@ header needs exactly one of lines=N and hex=...");
    if (hex) {
      if (iec450) return fail("iec450 goes with lines=N; hex= holds the whole datagram");
      d.bytes = std::move(*hex);
    } else {
      if (*count >= lines.size() - i)  // not i + count: a huge count would wrap around
        return fail("lines=" + std::to_string(*count) + " but the file ends after " +
                    std::to_string(lines.size() - 1 - i) + " more lines");
      if (iec450) d.bytes = std::string(iec450_header);
      for (std::size_t k = 1; k <= *count; ++k) d.bytes.append(lines[i + k]).append("\r\n");
      i += *count;
    }
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace echotwin::protocol
