#pragma once
// Ingest: datagram bytes -> sentences -> own-ship state, with a counter per reject reason.
// No sockets here, so it is tested without a network.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "core/ship/own_ship.hpp"
#include "protocol/nmea/parse_error.hpp"

namespace echotwin::server {

struct IngestCounters {
  std::uint64_t datagrams = 0;
  std::uint64_t bytes = 0;
  std::uint64_t accepted = 0;  ///< sentences that updated the state
  std::array<std::uint64_t, protocol::parse_error_count> rejected{};  ///< per ParseError
  std::map<std::string, std::uint64_t> unknown;  ///< well-framed sentences we do not decode, by formatter

  std::uint64_t rejected_total() const;
};

class Ingest {
 public:
  explicit Ingest(core::OwnShipTracker& tracker) : tracker_(tracker) {}

  /// Handles one datagram (or one chunk of a TCP stream) received at receive_t_s.
  void on_datagram(std::string_view bytes, double receive_t_s);
  const IngestCounters& counters() const { return counters_; }

 private:
  void on_line(std::string_view line, double receive_t_s);
  void reject(protocol::ParseError e) { ++counters_.rejected[static_cast<std::size_t>(e)]; }

  core::OwnShipTracker& tracker_;
  IngestCounters counters_;
};

}  // namespace echotwin::server
