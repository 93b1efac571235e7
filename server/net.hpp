#pragma once
// Socket-side pieces of the daemon (Asio). Everything runs on one io_context thread.

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

// Boost 1.74 awaitable.hpp uses std::exchange without <utility> under C++20 (g++ 12).
#include <utility>

#include <boost/asio.hpp>

#include "server/client_queue.hpp"
#include "server/endpoint.hpp"
#include "server/hub.hpp"
#include "server/input_options.hpp"

namespace echotwin::server {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using udp = asio::ip::udp;

double wall_clock_s();
/// The address of an endpoint's text ("localhost" = 127.0.0.1); throws std::runtime_error.
asio::ip::address resolve_address(const std::string& a);

/// UDP NMEA input: unicast, or multicast when the address is a multicast group (joined on the
/// configured interface); every datagram from an allowed sender goes to the hub's ingest.
class UdpInput {
 public:
  UdpInput(asio::io_context& io, const Endpoint& at, Hub& hub, const UdpInputOptions& options = {});
  /// Several ships on one port (each with its own source-id filter, Ingest::set_source_filter):
  /// every datagram goes to every ship's ingest.
  void add_ship(Hub& hub) { hubs_.push_back(&hub); }
  void start() { receive(); }
  void stop();
  udp::endpoint local_endpoint() const { return socket_.local_endpoint(); }
  bool multicast() const { return multicast_; }

 private:
  void receive();
  bool allowed(const asio::ip::address& a) const;
  udp::socket socket_;
  Hub& hub_;
  std::vector<Hub*> hubs_;
  std::vector<asio::ip::address> allow_;
  bool multicast_ = false;
  udp::endpoint sender_;
  std::array<char, 65536> buffer_{};
};

class NmeaSession;

/// How far an NMEA TCP client may fall behind (config limits.nmea_*, docs/operations.md "Fan-out
/// and slow clients"). The defaults drop a client that stops reading at 1 Hz after the same 600
/// output ticks as the fixed queue before them, but one that lags keeps the newest minute.
struct NmeaTcpLimits {
  std::size_t queue_buffers = 60;  ///< output ticks a session may have queued (a minute at 1 Hz)
  std::size_t drop_limit = 540;    ///< ticks discarded in a row before the session is dropped
  std::size_t max_per_address = 0;  ///< connections from one address; 0 = no limit
  /// SO_SNDBUF of each session (bytes; Linux doubles it); 0 = the kernel's autotuning, which on
  /// loopback lets a silent client's socket take about 2.8 MB: hours of NMEA output.
  std::size_t send_buffer_bytes = 16384;
};

/// TCP NMEA output: any number of clients; each has a bounded drop-oldest queue
/// (server/client_queue.hpp) of shared, immutable buffers, one per output tick.
class NmeaTcpServer {
 public:
  NmeaTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, NmeaTcpLimits limits = {});
  void start() { accept(); }
  void stop();
  /// Queues one encoded buffer for every client; never waits for any of them. Returns the deepest
  /// client queue after it (buffers).
  std::size_t broadcast(std::shared_ptr<const std::string> sentences, std::size_t sentence_count);
  void remove(const std::shared_ptr<NmeaSession>& s, bool dropped);
  tcp::endpoint local_endpoint() const { return acceptor_.local_endpoint(); }
  Hub& hub() { return hub_; }
  const NmeaTcpLimits& limits() const { return limits_; }

 private:
  void accept();
  tcp::acceptor acceptor_;
  Hub& hub_;
  NmeaTcpLimits limits_;
  std::set<std::shared_ptr<NmeaSession>> sessions_;
  std::map<asio::ip::address, std::size_t> per_address_;
};

class NmeaSession : public std::enable_shared_from_this<NmeaSession> {
 public:
  NmeaSession(tcp::socket socket, NmeaTcpServer& server);
  void start();
  /// One output tick: may discard the oldest queued tick (counted) or drop the session.
  void send(std::shared_ptr<const std::string> buf, std::size_t sentence_count);
  void close();
  std::string peer() const { return peer_; }
  asio::ip::address address() const { return address_; }
  std::size_t queued() const { return queue_.size(); }

 private:
  void write_next();
  void read_and_discard();

  struct Tick {
    std::shared_ptr<const std::string> sentences;
    std::size_t sentence_count = 0;
  };

  tcp::socket socket_;
  NmeaTcpServer& server_;
  std::string peer_;
  asio::ip::address address_;
  ClientQueue<Tick> queue_;
  std::array<char, 1024> discard_{};
  bool closed_ = false;
};

/// HTTP on one port: /metrics (Prometheus text) and /api/state (JSON).
class HttpServer {
 public:
  HttpServer(asio::io_context& io, const Endpoint& at, Hub& hub);
  ~HttpServer();
  void start();
  void stop();
  tcp::endpoint local_endpoint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echotwin::server
