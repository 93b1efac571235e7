#pragma once
// Shared by the protocol_*_test.cpp files: frame a line and run one sentence parser on it.

#include <string>
#include <utility>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol::test {

template <class Parser>
auto parse_with(Parser parser, const std::string& line) -> decltype(parser(std::declval<const Sentence&>())) {
  auto s = parse_sentence(line);
  if (!s) return s.error();
  return parser(*s);
}

}  // namespace echotwin::protocol::test
