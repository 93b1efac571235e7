#pragma once
// Socket-side pieces of the daemon (Asio). Everything runs on one io_context thread, except the
// client sessions (NMEA TCP, echogram, consoles), which may live on the writer threads of a
// FanoutPool (server/fanout.hpp).

#include <array>
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

// Boost 1.74 awaitable.hpp uses std::exchange without <utility> under C++20 (g++ 12).
#include <utility>

#include <boost/asio.hpp>

#include "server/client_queue.hpp"
#include "server/endpoint.hpp"
#include "server/http_console.hpp"
#include "server/hub.hpp"
#include "server/input_options.hpp"

namespace echotwin::server {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using udp = asio::ip::udp;

double wall_clock_s();
/// The address of an endpoint's text ("localhost" = 127.0.0.1); throws std::runtime_error.
asio::ip::address resolve_address(const std::string& a);

/// The connections of every TCP server of one daemon (issue 18 item 4; docs/operations.md
/// "Connections and descriptors"): a global limit below the process's descriptor limit, one
/// per-address limit applied on every port (each port counts its own), the reserved descriptor
/// that lets an accept loop shed a connection when descriptors run out anyway, and the wrong-token
/// back-off (TokenGuard) of every port that takes the token.
class ConnectionGate : public std::enable_shared_from_this<ConnectionGate> {
 public:
  struct Options {
    std::size_t max_connections = 0;   ///< every port together; 0 = default_max_connections()
    std::size_t max_per_address = 64;  ///< one client address on one port
  };
  explicit ConnectionGate(Options options);
  ~ConnectionGate();
  /// RLIMIT_NOFILE's soft limit less room for what else the daemon opens (the logbook's SQLite
  /// files and journal, charts, the bus, sockets, the reserve): soft - max(64, soft / 8).
  static std::size_t default_max_connections();
  /// A slot held while the connection is open; empty when a limit refuses it (counted).
  std::shared_ptr<void> admit(const void* port, const asio::ip::address& address);
  /// Closes the reserved descriptor so that one more accept succeeds; reserve() takes it back.
  void release_reserve();
  void reserve();

  std::size_t open() const { return open_; }
  std::size_t max_connections() const { return options_.max_connections; }
  std::size_t max_per_address() const { return options_.max_per_address; }
  std::uint64_t refused_global = 0;       ///< over max_connections
  std::uint64_t refused_per_address = 0;  ///< over max_per_address
  std::uint64_t accept_errors = 0;        ///< accepts that failed for want of descriptors (EMFILE, ENFILE)
  std::uint64_t shed = 0;                 ///< connections accepted on the reserve and closed at once
  TokenGuard tokens;

 private:
  Options options_;
  std::size_t open_ = 0;
  std::map<std::pair<const void*, asio::ip::address>, std::size_t> per_address_;
  int reserve_fd_ = -1;
};

/// A listening TCP socket whose accept loop obeys a ConnectionGate: connections over a limit are
/// closed at once (after `refusal`, when set, is written without waiting: an HTTP 503); when the
/// process is out of descriptors (EMFILE, ENFILE) it sheds the newest connection on the reserved
/// descriptor, pauses accepting for pause_s and logs at most once per log_interval_s with the
/// count since, so that a flood never becomes a busy loop or megabytes of log.
class Listener {
 public:
  static constexpr double pause_s = 0.1;
  static constexpr double log_interval_s = 10.0;
  using OnConnection = std::function<void(tcp::socket, std::shared_ptr<void> slot)>;
  Listener(asio::io_context& io, const tcp::endpoint& at, std::shared_ptr<ConnectionGate> gate, std::string name,
           std::string refusal = {});
  ~Listener();
  /// Starts accepting; on_refused runs for every connection a limit refused (the port's counter).
  void start(OnConnection on_connection, std::function<void()> on_refused);
  void stop();
  tcp::endpoint local_endpoint() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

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
class FanoutPool;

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
  /// The daemon's connection gate (shared by every port); null = one of this server's own.
  std::shared_ptr<ConnectionGate> gate;
  /// The writer threads the sessions live on (server/fanout.hpp); null = the server's io thread.
  FanoutPool* fanout = nullptr;
  /// Output ticks one write may take from a client's queue (one gather write for a client behind).
  std::size_t write_batch = 16;
};

/// TCP NMEA output: any number of clients; each has a bounded drop-oldest queue
/// (server/client_queue.hpp) of shared, immutable buffers, one per output tick.
///
/// Threads: the server (listener, broadcast, hub.out) is the io thread's. With a FanoutPool each
/// session lives on the io thread or one writer thread (accepted sessions go round them in turn)
/// and only that thread touches it and its shard's set; broadcast posts one job per writer and
/// writes the io thread's share itself. The sessions'
/// counters are atomics (Totals) folded into hub.out on the io thread at every broadcast, so
/// nmea_bytes, nmea_sentences and nmea_buffers_dropped lag the wire by at most one output tick.
/// The pool must be stopped (FanoutPool::stop) before the server is destroyed: its sessions refer
/// to it (run_daemon stops the pool after the loop, before the ships go).
class NmeaTcpServer {
 public:
  NmeaTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, NmeaTcpLimits limits = {});
  ~NmeaTcpServer();
  void start();
  void stop();
  /// Queues one encoded buffer for every client; never waits for any of them. The clients are
  /// one list that the io thread and the writers work through together (each takes the next
  /// client not yet taken), so a writer woken late finds its share already written and one woken
  /// early halves the burst. Returns the deepest client queue: this tick's on the io thread's
  /// part, the tick before's on the writers'.
  std::size_t broadcast(std::shared_ptr<const std::string> sentences, std::size_t sentence_count);
  tcp::endpoint local_endpoint() const { return listener_.local_endpoint(); }
  const NmeaTcpLimits& limits() const { return limits_; }

  /// What the sessions add to, on their threads.
  struct Totals {
    std::atomic<std::uint64_t> bytes{0}, sentences{0}, buffers_dropped{0};
  };
  /// The sessions one thread owns (their reads, asynchronous writes and close): touched on that
  /// thread only.
  struct Shard {
    asio::io_context* io = nullptr;
    std::set<std::shared_ptr<NmeaSession>> sessions;
  };

 private:
  friend class NmeaSession;
  /// A session left (on its thread): drops it from its shard and the list, then counts it on the io thread.
  void remove(Shard& shard, const std::shared_ptr<NmeaSession>& s, bool dropped);
  /// Gives a connection slot back on the io thread (the gate is the io thread's).
  void release_slot(std::shared_ptr<void> slot);
  void fold_totals();

  asio::io_context& io_;
  NmeaTcpLimits limits_;
  Listener listener_;
  Hub& hub_;
  std::vector<std::unique_ptr<Shard>> shards_;
  std::size_t next_shard_ = 0;
  std::mutex list_mutex_;
  std::vector<std::shared_ptr<NmeaSession>> list_;  ///< every open session, whichever shard owns it
  /// The last ticks, by number, for a client that a stalled thread kept from one: the thread that
  /// brings it a newer tick sends it the ones it missed first, so its stream stays in order.
  struct RecentTick {
    std::uint64_t number = 0;
    std::shared_ptr<const std::string> sentences;
    std::size_t sentence_count = 0;
  };
  static constexpr std::size_t recent_ticks = 16;
  std::mutex recent_mutex_;
  std::array<RecentTick, recent_ticks> recent_{};
  /// The last tick's number: written by the io thread (broadcast), read by a new session to
  /// start after it.
  std::atomic<std::uint64_t> last_tick_number_{0};
  /// The ticks numbered after `after` and before `before` that are still kept, oldest first.
  std::vector<RecentTick> ticks_between(std::uint64_t after, std::uint64_t before);
  std::shared_ptr<std::atomic<std::size_t>> last_deepest_;  ///< the tick before's deepest queue
  Totals totals_;
  std::uint64_t folded_bytes_ = 0, folded_sentences_ = 0, folded_dropped_ = 0;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  ///< for jobs posted to the io thread
};

/// One NMEA TCP client. Its shard's thread owns the socket's reads, asynchronous writes and close;
/// a tick's send() may come from any thread of a broadcast and is serialised with those by the
/// session's mutex (held across the send system call, so the descriptor cannot be closed, and its
/// number reused, under it).
class NmeaSession : public std::enable_shared_from_this<NmeaSession> {
 public:
  NmeaSession(tcp::socket socket, NmeaTcpServer& server, NmeaTcpServer::Shard& shard, std::shared_ptr<void> slot);
  void start();
  /// One output tick, from any thread: may discard the oldest queued tick (counted) or drop the
  /// session. With nothing queued it is written at once by one non-blocking send() on the calling
  /// thread (the common case: a client that keeps up); what the kernel does not take (a client
  /// behind) is queued and written asynchronously by the owner.
  /// `number` is the tick's (NmeaTcpServer's count): a tick this client already has is skipped,
  /// and ticks it missed (a thread that took it for an older tick stalled) go out first.
  /// Returns the session's queue depth after it (ticks queued or being written, not the rest of a
  /// partly sent one; 0 once it failed or closed).
  std::size_t send(std::uint64_t number, std::shared_ptr<const std::string> buf, std::size_t sentence_count);
  /// On the owner's thread.
  void close();
  std::string peer() const { return peer_; }
  asio::ip::address address() const { return address_; }

 private:
  void write_next();  ///< on the owner's thread
  void read_and_discard();
  /// The socket failed or its client went (on the owner's thread): closes it and leaves the server.
  void fail(bool dropped);
  /// One tick to the kernel or the queue, the mutex held by `lock`; false when the session failed
  /// (the lock is released then).
  bool deliver(std::unique_lock<std::mutex>& lock, std::shared_ptr<const std::string> buf, std::size_t sentence_count);

  struct Tick {
    std::shared_ptr<const std::string> sentences;
    std::size_t sentence_count = 0;
  };

  tcp::socket socket_;
  NmeaTcpServer& server_;
  NmeaTcpServer::Shard& shard_;
  std::string peer_;
  asio::ip::address address_;
  std::array<char, 1024> discard_{};
  mutable std::mutex mutex_;  ///< guards what follows, and the descriptor across a send()
  ClientQueue<Tick> queue_;
  std::shared_ptr<void> slot_;  ///< the gate's count of this connection, given back on close
  bool closed_ = false;
  bool failing_ = false;       ///< a fail() is on its way to the owner: send nothing more
  bool write_posted_ = false;  ///< a write_next() is on its way to the owner
  std::uint64_t last_tick_ = 0;  ///< the number of the last tick sent or queued
};

/// What the HTTP server takes besides its address (config "http_allowed_hosts",
/// "http_allowed_origins"; the daemon's connection gate).
struct HttpOptions {
  OriginPolicy origins;
  std::shared_ptr<ConnectionGate> gate;  ///< null = one of the server's own
  FanoutPool* fanout = nullptr;          ///< the consoles' writer threads (server/fanout.hpp); null = the io thread
};

/// HTTP on one port: /metrics (Prometheus text) and /api/state (JSON).
class HttpServer {
 public:
  HttpServer(asio::io_context& io, const Endpoint& at, Hub& hub, HttpOptions options = {});
  ~HttpServer();
  void start();
  void stop();
  tcp::endpoint local_endpoint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echotwin::server
