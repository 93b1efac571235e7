#pragma once
// Socket-side pieces of the daemon (Asio). Everything runs on one io_context thread.

#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

// Boost 1.74 awaitable.hpp uses std::exchange without <utility> under C++20 (g++ 12).
#include <utility>

#include <boost/asio.hpp>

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

/// TCP NMEA output: any number of clients; each has a bounded queue of shared, immutable buffers.
class NmeaTcpServer {
 public:
  NmeaTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, std::size_t max_per_address = 0);
  void start() { accept(); }
  void stop();
  /// Queues one encoded buffer for every client; never waits for any of them.
  void broadcast(std::shared_ptr<const std::string> sentences, std::size_t sentence_count);
  void remove(const std::shared_ptr<NmeaSession>& s, bool dropped);
  tcp::endpoint local_endpoint() const { return acceptor_.local_endpoint(); }
  Hub& hub() { return hub_; }

 private:
  void accept();
  tcp::acceptor acceptor_;
  Hub& hub_;
  std::set<std::shared_ptr<NmeaSession>> sessions_;
  std::size_t max_per_address_ = 0;  ///< 0 = no limit
  std::map<asio::ip::address, std::size_t> per_address_;
};

class NmeaSession : public std::enable_shared_from_this<NmeaSession> {
 public:
  NmeaSession(tcp::socket socket, NmeaTcpServer& server);
  void start();
  void send(std::shared_ptr<const std::string> buf, std::size_t sentence_count);
  void close();
  std::string peer() const { return peer_; }
  asio::ip::address address() const { return address_; }

 private:
  void write_next();
  void read_and_discard();

  // A client this far behind is not reading: at 1 Hz this is about ten minutes of output.
  static constexpr std::size_t max_queue = 600;

  tcp::socket socket_;
  NmeaTcpServer& server_;
  std::string peer_;
  asio::ip::address address_;
  std::deque<std::pair<std::shared_ptr<const std::string>, std::size_t>> queue_;
  std::array<char, 1024> discard_{};
  bool writing_ = false;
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
