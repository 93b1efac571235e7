#include "protocol/nmea/datagram.hpp"

namespace echotwin::protocol {

Result<TaggedSentence> parse_tagged_line(std::string_view line, FrameOptions options) {
  TaggedSentence out;
  if (!line.empty() && line.front() == '\\') {
    const std::size_t close = line.find('\\', 1);
    if (close == std::string_view::npos) return ParseError::bad_tag_block;
    auto tag = parse_tag_block(line.substr(1, close - 1));
    if (!tag) return tag.error();
    out.tag = *tag;
    line.remove_prefix(close + 1);
  }
  auto s = parse_sentence(line, options);
  if (!s) return s.error();
  out.sentence = *s;
  return out;
}

std::string format_iec450(std::string_view source_id, long long line_count, std::optional<double> unix_time_s,
                          std::string_view framed_sentence) {
  TagBlock t;
  t.source = source_id;
  t.line_count = line_count;
  t.unix_time_s = unix_time_s;
  std::string out(iec450_header);
  out += format_tag_block(t);
  out.append(framed_sentence);
  return out;
}

}  // namespace echotwin::protocol
