#pragma once

#include <string_view>

#include "core/result.hpp"

namespace echotwin::protocol {

/// Why a line of NMEA input was refused. Each kind has its own reject counter in the daemon.
enum class ParseError {
  empty,             ///< nothing but whitespace
  bad_framing,       ///< no '$'/'!' start, bad address, control or non-ASCII bytes, bad '*hh'
  too_long,          ///< more than 82 characters including '$' and CR LF (IEC 61162-1)
  missing_checksum,  ///< no '*hh' and the source does not allow that
  bad_checksum,      ///< '*hh' does not match the XOR of the sentence body
  unknown_sentence,  ///< well framed, but a formatter we do not decode
  missing_field,     ///< fewer fields than the sentence needs
  bad_field,         ///< a field that is not empty and not a valid value
  bad_tag_block,     ///< an NMEA 4 TAG block (\...*hh\) that is malformed or unterminated
  bad_tag_checksum,  ///< a TAG block whose *hh does not match the XOR of its contents
  source_not_allowed,  ///< a datagram from a sender outside the input's allow list
  implausible,       ///< well formed, but a value no sensor can report (core/ship plausibility limits)
};

inline constexpr int parse_error_count = 12;

/// Stable snake_case name, used in metrics labels and in JSON output.
constexpr std::string_view parse_error_name(ParseError e) {
  switch (e) {
    case ParseError::empty: return "empty";
    case ParseError::bad_framing: return "bad_framing";
    case ParseError::too_long: return "too_long";
    case ParseError::missing_checksum: return "missing_checksum";
    case ParseError::bad_checksum: return "bad_checksum";
    case ParseError::unknown_sentence: return "unknown_sentence";
    case ParseError::missing_field: return "missing_field";
    case ParseError::bad_field: return "bad_field";
    case ParseError::bad_tag_block: return "bad_tag_block";
    case ParseError::bad_tag_checksum: return "bad_tag_checksum";
    case ParseError::source_not_allowed: return "source_not_allowed";
    case ParseError::implausible: return "implausible";
  }
  return "unknown";
}

template <class T>
using Result = core::Result<T, ParseError>;

}  // namespace echotwin::protocol
