// libFuzzer target over everything a datagram goes through before it reaches the estimator:
// the -450 header, TAG blocks, framing and checksum, every sentence decoder, the observation
// mapping, and for every decoded output sentence a format -> parse round trip that must succeed.
// Links echotwin_protocol only (STYLE.md).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"

using namespace echotwin::protocol;

namespace {
void must(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  for (bool lenient : {false, true}) {
    FrameOptions o;
    o.allow_missing_checksum = lenient;
    std::size_t outcomes = 0;
    for_each_sentence(bytes, o, [&](Result<TaggedSentence>&& r) {
      ++outcomes;
      if (!r) return;
      must(r->sentence.field_count <= max_fields);
      auto d = decode_sentence(r->sentence);
      if (!d) return;
      const auto obs = observations_of(*d, r->tag ? &*r->tag : nullptr);
      must(obs.count <= obs.items.size());
      (void)decoded_kind(*d);
      // Our output sentences must always re-frame (checksum, 82 characters for ALR text).
      if (auto* a = std::get_if<Alr>(&*d)) {
        const auto line = format_alr(*a);
        must(line.size() <= max_sentence_chars);
        must(parse_sentence(line).ok());
      }
      if (auto* h = std::get_if<Hbt>(&*d)) must(parse_sentence(format_hbt(*h)).ok());
    });
    must(outcomes >= 1);
  }
  return 0;
}
