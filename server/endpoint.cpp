#include "server/endpoint.hpp"

#include <charconv>

namespace echotwin::server {

std::string Endpoint::to_string() const {
  return (scheme.empty() ? "" : scheme + "://") + address + ":" + std::to_string(port);
}

std::optional<Endpoint> parse_endpoint(std::string_view text, std::string_view default_scheme,
                                       std::string_view allowed_schemes) {
  Endpoint e;
  const auto sep = text.find("://");
  if (sep != std::string_view::npos) {
    e.scheme = std::string(text.substr(0, sep));
    text.remove_prefix(sep + 3);
  } else {
    e.scheme = std::string(default_scheme);
  }
  // The scheme must be one of the allowed ones, as a whole word.
  bool allowed = false;
  std::string_view rest = allowed_schemes;
  while (!rest.empty()) {
    const auto c = rest.find(',');
    if (rest.substr(0, c) == e.scheme) allowed = true;
    if (c == std::string_view::npos) break;
    rest.remove_prefix(c + 1);
  }
  if (!allowed) return std::nullopt;

  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) return std::nullopt;
  std::string_view addr = text.substr(0, colon);
  std::string_view port = text.substr(colon + 1);
  if (addr.size() > 2 && addr.front() == '[' && addr.back() == ']') addr = addr.substr(1, addr.size() - 2);
  unsigned p = 0;
  auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
  if (ec != std::errc{} || end != port.data() + port.size() || p > 65535 || port.empty()) return std::nullopt;
  e.address = std::string(addr);
  e.port = static_cast<std::uint16_t>(p);
  return e;
}

}  // namespace echotwin::server
