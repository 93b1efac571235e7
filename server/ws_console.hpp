#pragma once
// /ws: the browser consoles (Boost.Beast WebSocket). One ConsoleFeed per ship and HTTP server
// (/ws?ship=ID|INDEX picks it) encodes each of its ship's pings once and shares the buffer among
// that ship's consoles; each console has a bounded queue and loses its oldest ping frames
// (counted) when it cannot keep up, so no console ever delays another, a ping, or the input.
// Protocol: docs/protocol.md "Console WebSocket".
//
// Threads (docs/performance.md "Fan-out on the cores"): with a FanoutPool each console's
// WebSocket lives on a writer thread (the upgraded connection's descriptor is handed over; consoles
// go round the writers in turn); the feed, its counters and everything a message acts on stay on
// the io thread. A message a console sends is posted to the io thread, answered there (the replies
// posted back), and the console reads no more until that is done; the feed posts each broadcast
// (a ping frame, the 1 Hz state, settings) once per writer. The writers count what they write in
// atomics (Totals) that counters() reads.

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <set>
#include <string>

// Boost 1.74 awaitable.hpp uses std::exchange without <utility> under C++20 (g++ 12).
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "server/http_console.hpp"
#include "server/hub.hpp"

namespace echotwin::server {

class ConsoleSession;
class FanoutPool;

/// Counters of the consoles of one HTTP server, for /metrics.
struct ConsoleCounters {
  std::uint64_t clients = 0;
  std::uint64_t clients_total = 0;
  std::uint64_t clients_dropped = 0;   ///< disconnected for not reading
  std::uint64_t frames_sent = 0;       ///< ping frames written, summed over consoles
  std::uint64_t frames_dropped = 0;    ///< ping frames a slow console lost from its queue
  std::uint64_t bytes_sent = 0;
  std::uint64_t messages_in = 0;       ///< control and auth messages received
  std::uint64_t messages_rejected = 0; ///< malformed, unknown or refused
  std::uint64_t max_queue_depth = 0;   ///< deepest console queue seen (messages)
};

/// What a console's connection brought with it (server/http_server.cpp decides): its rights now,
/// the rule for later "auth" messages (the feed's, closed to a page of an allow-listed origin,
/// which needs the token even on 127.0.0.1), the wrong-token back-off and the client's address.
struct ConsoleAccess {
  bool control = false;
  ControlPolicy policy;
  std::shared_ptr<TokenGuard> tokens;  ///< the daemon's (shared with every port); never null
  std::string address;
};

class ConsoleFeed final : public Publisher, public std::enable_shared_from_this<ConsoleFeed> {
 public:
  /// fanout: the writer threads the consoles live on (server/fanout.hpp); null = the io thread.
  ConsoleFeed(boost::asio::io_context& io, Hub& hub, ControlPolicy policy, FanoutPool* fanout = nullptr);
  /// Registers with the ship's publishers and starts the 1 Hz state push.
  void start();
  void stop();

  /// Takes over an upgraded HTTP connection.
  void accept(boost::beast::tcp_stream stream, boost::beast::http::request<boost::beast::http::string_body> req,
              ConsoleAccess access, std::shared_ptr<void> slot);

  /// Settings as every console of this ship sees them: the device's plus the display keys they share.
  nlohmann::json settings() const;
  /// Applies a settings patch from a console or PUT /api/settings (display keys here, the rest via
  /// apply_settings); on success every console gets the new settings.
  ControlOutcome apply(nlohmann::json patch);

  /// A playback request (pause, speed, seek: PlaybackControl::control) from a console or POST
  /// /api/playback; on success every console gets the new playback status at once. Refused when
  /// the daemon runs live.
  ControlOutcome playback(const nlohmann::json& request);

  const ControlPolicy& policy() const { return policy_; }
  /// The counters, with what the writers wrote so far.
  const ConsoleCounters& counters() const;
  ConsoleCounters& counters();
  Hub& hub() { return hub_; }

  void add(const std::shared_ptr<ConsoleSession>& s);
  void remove(const std::shared_ptr<ConsoleSession>& s, bool dropped);
  /// Hello, settings and state for a console that just connected.
  void greet(ConsoleSession& s);

  /// What the consoles' writers add to, on their threads.
  struct Totals {
    std::atomic<std::uint64_t> frames_sent{0}, frames_dropped{0}, bytes_sent{0}, max_queue_depth{0};
  };
  Totals& totals() { return totals_; }
  boost::asio::io_context& io() { return io_; }

 private:
  void on_ping(const std::shared_ptr<const core::Ping>& ping, const core::Sounding& sounding) override;
  void on_settings(const nlohmann::json& settings) override;
  void on_playback() override;
  void broadcast_text(const nlohmann::json& message);
  void send_all(const std::shared_ptr<const std::string>& buf, bool binary);
  void tick();
  std::shared_ptr<const std::string> state_message() const;

  boost::asio::io_context& io_;
  boost::asio::steady_timer timer_;
  Hub& hub_;
  ControlPolicy policy_;
  FanoutPool* fanout_;
  std::size_t next_writer_ = 0;
  DisplaySettings display_;
  std::set<std::shared_ptr<ConsoleSession>> sessions_;
  mutable ConsoleCounters counters_;
  Totals totals_;
  bool stopped_ = false;
};

/// One console. Its WebSocket and queue are its thread's (a writer's, or the io thread's); its
/// access (rights, wrong tokens) is the io thread's, where its messages are answered.
class ConsoleSession : public std::enable_shared_from_this<ConsoleSession> {
 public:
  ConsoleSession(boost::beast::tcp_stream stream, std::shared_ptr<ConsoleFeed> feed, ConsoleAccess access,
                 std::shared_ptr<void> slot);
  /// On its thread (the stream's).
  void start(boost::beast::http::request<boost::beast::http::string_body> req);
  /// Queues a message from any thread (posted to the console's); a ping frame may push out the
  /// oldest queued ping frame (counted).
  void send(std::shared_ptr<const std::string> data, bool binary);
  /// Closes it, from any thread.
  void close();
  /// The io thread's view.
  bool control() const { return access_.control; }
  const ControlPolicy& policy() const { return access_.policy; }
  /// The console's thread.
  boost::asio::any_io_executor executor() { return ws_.get_executor(); }
  /// Queues a message; on the console's thread.
  void queue(std::shared_ptr<const std::string> data, bool binary);

  // A console this far behind loses its oldest ping frames: 64 frames is 16 s of dual-frequency
  // pings at the fastest rate, more than any browser hiccup.
  static constexpr std::size_t max_queued_frames = 64;
  // Text messages (settings, state, replies) are never dropped; this many queued means a dead peer.
  static constexpr std::size_t max_queued_text = 256;
  // A write that has not finished in this long means the console stopped reading.
  static constexpr double max_write_stall_s = 30.0;
  static constexpr std::size_t max_message_bytes = 16 * 1024;

 private:
  void read();
  /// One message the console sent, on the io thread.
  void on_message(std::string_view text);
  void reply(const nlohmann::json& j);
  void write_next();
  void close_here();
  /// Too many wrong tokens: close once the queued replies are written (on the console's thread).
  void close_after_replies();

  struct Out {
    std::shared_ptr<const std::string> data;
    bool binary;
  };
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  std::shared_ptr<ConsoleFeed> feed_;
  ConsoleAccess access_;     ///< io thread
  unsigned wrong_tokens_ = 0;  ///< io thread
  std::shared_ptr<void> slot_;  ///< the per-address connection count, held while connected
  boost::beast::flat_buffer in_;
  std::deque<Out> queue_;
  std::size_t queued_frames_ = 0;
  bool open_ = false;
  bool writing_ = false;
  bool closed_ = false;
  bool closing_ = false;  ///< too many wrong tokens: close once the queued replies are written
  double write_started_s_ = 0.0;
};

}  // namespace echotwin::server
