#pragma once
// The sentence registry: one row per sentence kind echotwin knows (gpsd's nmea_phrase[] in
// driver_nmea0183.c is the model). A row names the kind, says how it is recognised (formatter, or a
// test for a proprietary address), which decoder reads it, and what it tells the own-ship
// estimator; a row without a decoder is a kind we know and ignore (counted as ignored, neither
// taken nor refused). A new sentence is its own file (struct, parse_, observe, describe) plus one
// row in registry.cpp and its type in Decoded (decode.hpp).

#include <cstddef>
#include <span>
#include <string_view>

#include "protocol/nmea/decode.hpp"

namespace echotwin::protocol {

struct SentenceRow {
  std::string_view name;       ///< counted and reported under this name: "GGA", "PSXN23", "RPM"
  std::string_view formatter;  ///< the formatter it answers to; empty for a proprietary sentence
  bool (*proprietary)(const Sentence&) = nullptr;  ///< recognises a proprietary sentence
  Result<Decoded> (*decode)(const Sentence&) = nullptr;  ///< null: an ignored kind
  std::size_t index = 0;       ///< its Decoded alternative (Ignored for an ignored kind)
  std::string_view observes;   ///< what it gives the estimator, e.g. "position, time"; "" nothing

  bool ignored() const { return decode == nullptr; }
};

/// Every row, decoded kinds first (roughly in order of how often bridges send them), then the
/// ignored kinds.
std::span<const SentenceRow> sentence_rows();

/// The row a framed sentence belongs to, or nullptr for a kind without one (unknown_sentence).
const SentenceRow* find_row(const Sentence& s);

}  // namespace echotwin::protocol
