// libFuzzer target over the record file reader (protocol/nmea/record_file.hpp): any bytes as a
// file must parse or fail with a line inside the file, never crash; and any bytes as a datagram
// must come back byte for byte through format_record -> parse_record_file.
// Links echotwin_protocol only (STYLE.md).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "protocol/nmea/record_file.hpp"

using namespace echotwin::protocol;

namespace {
void must(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::size_t lines = 1;
  for (char c : bytes) lines += c == '\n';
  const auto file = parse_record_file(bytes);
  if (file) {
    for (const auto& d : *file) must(d.line >= 1 && d.line <= lines);
  } else {
    must(file.error().line >= 1 && file.error().line <= lines && !file.error().reason.empty());
  }

  RecordedDatagram d;
  d.receive_t_s = size % 2 ? std::optional<double>(1.7e9 + static_cast<double>(size)) : std::nullopt;
  d.source = size % 3 ? "udp://127.0.0.1:4000" : "";
  d.bytes = std::string(bytes);
  const auto back = parse_record_file(format_record(d));
  must(back.ok());
  // An empty datagram without time or source has nothing to say: written as "#@ hex=" and read
  // back as one empty datagram, like any other.
  must(back->size() == 1);
  must((*back)[0].bytes == d.bytes);
  must((*back)[0].source == d.source);
  must((*back)[0].receive_t_s.has_value() == d.receive_t_s.has_value());
  return 0;
}
