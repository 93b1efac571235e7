#pragma once
// NMEA output over UDP: plain unicast datagrams (each output tick's sentences in one datagram),
// and IEC 61162-450 (one sentence per UdPbC datagram with a TAG block s: SFI, n: line count and
// c: time; to a multicast group, e.g. 239.192.0.4:60004 "NAVD", or to a unicast address for tests).

#include <string>
#include <vector>

#include "server/net.hpp"
#include "server/pipeline.hpp"

namespace echotwin::server {

struct Iec450OutputConfig {
  std::string group = "239.192.0.4";  ///< IEC 61162-450 NAVD
  std::uint16_t port = 60004;
  std::string source_id = "SD0001";   ///< SFI: talker + 4 digits
  std::string interface;              ///< outbound interface address for multicast; empty = default
  int ttl = 1;                        ///< multicast hops (-450 networks are one segment)
  friend bool operator==(const Iec450OutputConfig&, const Iec450OutputConfig&) = default;
};

class NmeaUdpOutput {
 public:
  /// Plain NMEA datagrams to a unicast (or multicast) address.
  NmeaUdpOutput(asio::io_context& io, const Endpoint& to, Hub& hub);
  /// IEC 61162-450 datagrams.
  NmeaUdpOutput(asio::io_context& io, const Iec450OutputConfig& cfg, Hub& hub);
  void send(const NmeaBatch& batch, double unix_time_s);
  std::string describe() const;

 private:
  void send_one(std::shared_ptr<const std::string> d);
  udp::socket socket_;
  udp::endpoint to_;
  Hub& hub_;
  bool iec450_ = false;
  std::string source_id_;
  long long line_count_ = 0;
};

}  // namespace echotwin::server
