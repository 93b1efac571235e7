#pragma once
// What arrives in one UDP datagram (or one TCP read): one or more lines, each an optional NMEA 4
// TAG block followed by a sentence, optionally behind the IEC 61162-450 header.
//
//   plain      $GPHDT,274.07,T*03<CR><LF>$GPGGA,...*hh<CR><LF>
//   TAG        \s:GP0001,c:1704110400*5B\$GPHDT,274.07,T*03<CR><LF>
//   -450       UdPbC<NUL>\s:SD0001,n:1,c:1704110400*65\$SDDPT,12.3,0.5*62<CR><LF>
//
// IEC 61162-450 "lightweight Ethernet": the 6-byte header 'U','d','P','b','C',NUL starts the
// datagram (Signal K NMEA0183-IEC61162-450-server-plugin MULTICASTPREFIX); other -450 headers
// (binary file transfer, from memory RaUdP/RrUdP, not verified) are refused as bad framing.
// Lines split at CR and/or LF; bare LF and lone CR occur in real traffic.

#include <optional>
#include <string>
#include <string_view>

#include "protocol/nmea/sentence.hpp"
#include "protocol/nmea/tag_block.hpp"

namespace echotwin::protocol {

inline constexpr std::string_view iec450_header{"UdPbC\0", 6};

struct TaggedSentence {
  std::optional<TagBlock> tag;
  Sentence sentence;
  bool iec450 = false;  ///< the datagram had the UdPbC header
};

/// One line: an optional "\...*hh\" TAG block, then a sentence. Never throws.
Result<TaggedSentence> parse_tagged_line(std::string_view line, FrameOptions options = {});

/// Calls fn(Result<TaggedSentence>) once per non-empty line of a datagram; a datagram with no
/// line at all gives one ParseError::empty, so every datagram yields at least one outcome.
template <class Fn>
void for_each_sentence(std::string_view datagram, FrameOptions options, Fn&& fn) {
  bool iec450 = false;
  if (datagram.size() >= 5 && datagram.substr(0, 5) == iec450_header.substr(0, 5)) {
    if (datagram.size() < 6 || datagram[5] != '\0') {
      fn(Result<TaggedSentence>(ParseError::bad_framing));
      return;
    }
    iec450 = true;
    datagram.remove_prefix(iec450_header.size());
  }
  bool any = false;
  for_each_line(datagram, [&](std::string_view line) {
    any = true;
    auto r = parse_tagged_line(line, options);
    if (r.ok()) r.value().iec450 = iec450;
    fn(std::move(r));
  });
  if (!any) fn(Result<TaggedSentence>(ParseError::empty));
}

/// An IEC 61162-450 datagram: header, a TAG block with s: (the sender's SFI), n: and c:, then
/// the framed sentence (which must end in CR LF, as frame_sentence's output does).
std::string format_iec450(std::string_view source_id, long long line_count, std::optional<double> unix_time_s,
                          std::string_view framed_sentence);

}  // namespace echotwin::protocol
