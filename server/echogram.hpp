#pragma once
// Echogram publisher on TCP (default 10111): Ping protocol frames (protocol/ping, docs/protocol.md
// "Echogram") for every ping, and the set requests acting on the device through apply_settings.
//
// Fan-out: each ping is encoded once into one immutable buffer (profile 1300 + profile6_t 1308 +
// echotwin_ping_info 30100) shared by every session. Each session has a bounded queue
// (server/client_queue.hpp): when it is full the oldest ping frame is discarded (counted in
// echogram_frames_dropped); a session that has lost more than drop_limit frames in a row without a
// completed write is disconnected (echogram_clients_dropped). A session never delays another, a
// ping or the input: the io thread only appends a pointer to each queue.

#include <map>
#include <memory>
#include <set>
#include <string>

#include "protocol/ping/frame.hpp"
#include "server/client_queue.hpp"
#include "server/net.hpp"

namespace echotwin::server {

struct EchogramLimits {
  std::size_t queue_frames = 64;        ///< pings a session may have queued (about 30 s at 2 Hz)
  std::size_t drop_limit = 128;         ///< frames lost in a row before the session is dropped
  std::size_t max_per_address = 64;     ///< connections from one address
  std::size_t max_request_bytes = 1024; ///< largest client message payload; larger ones close the session
  std::size_t send_buffer_bytes = 0;    ///< each session's socket send buffer; 0 = the kernel's autotuning
  /// The daemon's connection gate and token back-off (server/net.hpp); null = one of its own.
  std::shared_ptr<ConnectionGate> gate;
};

/// The Ping-protocol frames of one ping, concatenated.
std::string encode_ping_frames(const core::Ping& ping, const core::Sounding& sounding, std::size_t ship_index,
                               double transducer_draft_m, double sound_speed_mps, bool input_stale);

class EchogramSession;

class EchogramTcpServer {
 public:
  EchogramTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, EchogramLimits limits = {});
  void start();
  void stop();
  tcp::endpoint local_endpoint() const { return listener_.local_endpoint(); }
  void remove(const std::shared_ptr<EchogramSession>& s, bool dropped);
  Hub& hub() { return hub_; }
  const EchogramLimits& limits() const { return limits_; }
  /// Whether a client of this server may change settings without presenting the token.
  bool open_control() const { return open_control_; }
  void broadcast(std::shared_ptr<const std::string> frames);
  ConnectionGate& gate() { return *limits_.gate; }

 private:
  EchogramLimits limits_;
  Listener listener_;
  Hub& hub_;
  bool open_control_ = false;
  std::set<std::shared_ptr<EchogramSession>> sessions_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

class EchogramSession : public std::enable_shared_from_this<EchogramSession> {
 public:
  EchogramSession(tcp::socket socket, EchogramTcpServer& server, std::shared_ptr<void> slot);
  void start();
  /// A ping's frames: may discard the oldest queued ping (counted) or drop the session.
  void send_ping(const std::shared_ptr<const std::string>& frames);
  void close();
  asio::ip::address address() const { return address_; }
  std::size_t queued() const { return queue_.size(); }

 private:
  void send_reply(std::string frame);
  void write_next();
  void read();
  void handle(const protocol::ping::Frame& f);

  tcp::socket socket_;
  EchogramTcpServer& server_;
  asio::ip::address address_;
  protocol::ping::FrameDecoder decoder_;
  std::array<char, 2048> read_buf_{};
  // Pings are droppable; replies are kept.
  ClientQueue<std::shared_ptr<const std::string>> queue_;
  std::shared_ptr<void> slot_;  ///< the gate's count of this connection, given back on close
  bool closed_ = false;
  bool authorised_ = false;
  unsigned wrong_tokens_ = 0;
  bool close_after_replies_ = false;  ///< too many wrong tokens: close once the replies are written
};

}  // namespace echotwin::server
