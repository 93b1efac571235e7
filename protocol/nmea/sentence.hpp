#pragma once
// NMEA 0183 / IEC 61162-1 sentence framing:
//
//   $TTFFF,f1,f2,...,fn*hh<CR><LF>      TT talker, FFF formatter, hh = XOR of the bytes between
//   !TTFFF,...*hh                       '$'/'!' and '*', two hex digits (either case accepted)
//   $PMMM...,f1,...*hh                  proprietary: 'P' + manufacturer code (no talker)
//
// At most 82 characters including '$' and CR LF. A Sentence is a view into the caller's text: it is
// valid only while that text lives.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "protocol/nmea/parse_error.hpp"

namespace echotwin::protocol {

inline constexpr std::size_t max_sentence_chars = 82;  // including '$' and CR LF
inline constexpr std::size_t max_fields = 40;

struct FrameOptions {
  bool allow_missing_checksum = false;  ///< only for sources configured to send none
};

struct Sentence {
  char start = '$';                ///< '$' or '!'
  std::string_view address;        ///< "GPGGA", or "PFEC" / "PSXN" for proprietary sentences
  std::string_view talker;         ///< "GP"; "P" for proprietary
  std::string_view formatter;      ///< "GGA"; for proprietary the manufacturer code ("FEC")
  std::array<std::string_view, max_fields> fields{};  ///< fields after the address
  std::size_t field_count = 0;
  bool had_checksum = false;

  bool proprietary() const { return talker == "P"; }
  /// Field i (0-based, after the address), or an empty view past the end.
  std::string_view field(std::size_t i) const { return i < field_count ? fields[i] : std::string_view{}; }
};

/// XOR of every byte of body (the text between '$'/'!' and '*').
std::uint8_t nmea_checksum(std::string_view body);

/// Frames one line (trailing CR/LF optional). Never throws.
Result<Sentence> parse_sentence(std::string_view line, FrameOptions options = {});

/// Builds "$" + body + "*hh\r\n" with the checksum in upper-case hex.
std::string frame_sentence(std::string_view body, char start = '$');

/// Calls fn(line) for every non-empty line of text split at CR and/or LF (a datagram or a TCP read).
template <class Fn>
void for_each_line(std::string_view text, Fn&& fn) {
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find_first_of("\r\n", begin);
    if (end == std::string_view::npos) end = text.size();
    if (end > begin) fn(text.substr(begin, end - begin));
    begin = end + 1;
  }
}

}  // namespace echotwin::protocol
