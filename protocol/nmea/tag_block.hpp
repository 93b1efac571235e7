#pragma once
// NMEA 0183 v4 TAG blocks, placed before a sentence on the same line:
//
//   \s:SD0001,n:1,c:1704110400*65\$SDDPT,...*hh
//    code:value pairs, comma-separated, then '*' and the XOR (two hex digits) of every character
//    between the opening '\' and the '*'.
//   c: UNIX time, seconds (NemaStudio) or milliseconds (Signal K's -450 plugin writes Date.now()):
//      up to 12 digits is seconds, more is milliseconds, the rule of @signalk/nmea0183-signalk
//      dist/lib/getTagBlock.js   d: destination id   g: sentence grouping   n: line count
//   r: relative time   s: source id (talker + 4 digits, e.g. SD0001)   t: free text
// (reference/nmea-interfaces.md §2.3). Published examples carry wrong checksums, so ours is checked
// against our own XOR, never against a copied "*hh". Lower-case and one-digit hex checksums are
// accepted: the Signal K plugin writes toString(16).

#include <optional>
#include <string>
#include <string_view>

#include "protocol/nmea/parse_error.hpp"

namespace echotwin::protocol {

/// A parsed TAG block. The string views point into the caller's text.
struct TagBlock {
  std::optional<double> unix_time_s;  ///< c:, converted to seconds
  std::string_view source;            ///< s:
  std::string_view destination;       ///< d:
  std::string_view group;             ///< g:
  std::optional<long long> line_count;  ///< n:
  std::optional<long long> relative_time;  ///< r:
  std::string_view text;              ///< t:
  friend bool operator==(const TagBlock&, const TagBlock&) = default;
};

/// Parses the text between the two backslashes: "s:SD0001,n:1,c:1704110400*65".
Result<TagBlock> parse_tag_block(std::string_view inner);
/// "\s:..,n:..,c:..*hh\" with the fields that are set, c: in whole seconds, checksum upper-case.
std::string format_tag_block(const TagBlock& t);

}  // namespace echotwin::protocol
