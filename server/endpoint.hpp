#pragma once
// "udp://ADDR:PORT" / "tcp://ADDR:PORT" / "ADDR:PORT" as given on the command line or in a config.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace echotwin::server {

struct Endpoint {
  std::string scheme;  ///< "udp", "tcp", or empty when the text had none
  std::string address;
  std::uint16_t port = 0;
  friend bool operator==(const Endpoint&, const Endpoint&) = default;
  std::string to_string() const;
};

/// Parses an endpoint; `default_scheme` is used when none is given. nullopt on any error, or when
/// the scheme is not one of `allowed_schemes` (comma-separated).
std::optional<Endpoint> parse_endpoint(std::string_view text, std::string_view default_scheme,
                                       std::string_view allowed_schemes);

}  // namespace echotwin::server
