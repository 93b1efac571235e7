#pragma once
// NMEA output over UDP: plain unicast or broadcast datagrams (each output tick's sentences in one
// datagram; SO_BROADCAST is set on every IPv4 plain output, so udp://255.255.255.255:10110 or a
// subnet's broadcast address works),
// and IEC 61162-450 (one sentence per UdPbC datagram with a TAG block s: SFI, n: line count and
// c: time; to a multicast group, e.g. 239.192.0.4:60004 "NAVD", or to a unicast address for tests).

#include <deque>
#include <optional>
#include <string>
#include <string_view>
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

/// NMEA output on a serial device (an RS-422/RS-232 port or a USB adapter to an ECDIS or VDR):
/// `serial:///dev/ttyUSB0?baud=4800&framing=8N1`. IEC 61162-1 is 4800 baud 8N1; 61162-2 38400.
struct SerialOutputConfig {
  std::string device;          ///< e.g. /dev/ttyUSB0
  unsigned baud = 4800;
  unsigned data_bits = 8;      ///< 5..8
  char parity = 'N';           ///< N, E or O
  unsigned stop_bits = 1;      ///< 1 or 2
  friend bool operator==(const SerialOutputConfig&, const SerialOutputConfig&) = default;
  std::string to_string() const;
};

/// Parses `serial://DEVICE[?baud=N][&framing=8N1]`; nullopt and why in *error on a bad spec.
std::optional<SerialOutputConfig> parse_serial_output(std::string_view text, std::string* error);

class NmeaSerialOutput {
 public:
  /// Opens and configures the device; throws std::runtime_error naming it when that fails.
  NmeaSerialOutput(asio::io_context& io, const SerialOutputConfig& cfg);
  /// One output tick's sentences. A line slower than the ticks never queues without bound: at most
  /// max_pending batches wait behind the write in flight; older ones are dropped and counted.
  void send(const NmeaBatch& batch);
  std::string describe() const { return cfg_.to_string(); }
  std::uint64_t bytes_written() const { return bytes_; }
  std::uint64_t batches_dropped() const { return dropped_; }
  static constexpr std::size_t max_pending = 4;

 private:
  void write_next();
  asio::serial_port port_;
  SerialOutputConfig cfg_;
  std::deque<std::string> pending_;
  bool writing_ = false;
  std::uint64_t bytes_ = 0, dropped_ = 0, errors_ = 0;
};

class NmeaUdpOutput {
 public:
  /// Plain NMEA datagrams to a unicast, broadcast (or multicast) address.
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
