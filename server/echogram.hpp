#pragma once
// Echogram publisher on TCP (default 10111): Ping protocol frames (protocol/ping, docs/protocol.md
// "Echogram") for every ping, and the set requests acting on the device through apply_settings.
//
// Fan-out: each ping's frames are encoded once per set of streams (profile 1300 + profile6_t 1308
// for every session from the start; echotwin_ping_info 30100 for those that sent continuous_start
// for it; PingFrames), into immutable buffers shared by the sessions that asked for that set. Each
// session has a bounded queue (server/client_queue.hpp): when it is full the oldest ping frame is
// discarded (counted in echogram_frames_dropped); a session that has lost more than drop_limit
// frames in a row without a completed write is disconnected (echogram_clients_dropped). A session
// never delays another, a ping or the input.
//
// Threads (docs/performance.md "Fan-out on the cores", "Echogram frames from the engine's
// thread"): with a FanoutPool the TCP sessions live on its writer threads, not on the io thread
// (accepted sessions go round them in turn): a session's owner runs its reads, its queued
// asynchronous writes and its close. A ping's frames are encoded once and sent by the thread that
// has the ping to every session with nothing queued or being written: in echotwind the engine
// thread that drew it (send_ping_now, before the hand-back to the io thread), else the io thread
// at the hand-back (on_ping; replay, tests, a ping without the engine). One non-blocking send()
// under the session's mutex, no job posted: neither the io thread's nor a writer's wake-up stands
// between the ping and its clients. A session behind gets the frames queued, and its owner
// writes them. The requests a client sends act on the Hub: the session decodes them on
// its writer and posts them to the io thread, which answers (handle_ping_request) and posts the
// replies and the client's new streams back; the session reads no more until they come. A writer
// touches no Hub: the counters are atomics the io thread folds into hub.out at every ping, a
// leaving session is counted, and its connection slot given back, on the io thread. The UDP
// port's datagrams are sent from a writer, through a second descriptor of the same socket
// (EchogramUdpServer).

#include <array>
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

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
  /// The writer threads the sessions live on (server/fanout.hpp); null = the server's io thread.
  FanoutPool* fanout = nullptr;
};

/// The Ping-protocol frames of one ping, concatenated (1300, 1308, 30100).
std::string encode_ping_frames(const core::Ping& ping, const core::Sounding& sounding, std::size_t ship_index,
                               double transducer_draft_m, double sound_speed_mps, bool input_stale);

/// The Ping-protocol frames of one ping, one message each. The profile's gain_setting is Ping1D's
/// index 0-6 (protocol/ping/messages.hpp ping1d_gain_index), on every port.
struct PingMessages {
  std::string profile, profile6, info;
};
PingMessages encode_ping_messages(const core::Ping& ping, const core::Sounding& sounding, std::size_t ship_index,
                                  double transducer_draft_m, double sound_speed_mps, bool input_stale);

/// One Ping-protocol client, a TCP session or a UDP sender: what it may do and what it streams.
struct PingClient {
  static constexpr unsigned stream_profile = 1, stream_profile6 = 2, stream_info = 4;
  std::string address;      ///< for the token back-off, shared with every port (the gate's TokenGuard)
  bool authorised = false;  ///< may send set requests
  unsigned wrong_tokens = 0;
  unsigned streams = 0;     ///< stream_* bits: what every ping sends it (continuous_start / _stop)
};

/// A ping's frames for one set of streams (PingClient::stream_* bits), in the order 1300, 1308, 30100.
std::string ping_frames_for(const PingMessages& m, unsigned streams);

/// One ping's frames, encoded when first asked for, on whichever thread asks (a writer), once:
/// what encode_ping_messages takes is copied in on the io thread (the ping itself is immutable).
class PingFrames {
 public:
  PingFrames(std::shared_ptr<const core::Ping> ping, const core::Sounding& sounding, std::size_t ship_index,
             double transducer_draft_m, double sound_speed_mps, bool input_stale);
  /// The frames of one set of streams (1..7), one shared buffer per set. Thread-safe.
  std::shared_ptr<const std::string> for_streams(unsigned streams);
  /// The three messages (1300, 1308, 30100), each its own buffer (the UDP port's datagrams). Thread-safe.
  const std::array<std::shared_ptr<const std::string>, 3>& messages();

 private:
  void encode();
  std::shared_ptr<const core::Ping> ping_;
  core::Sounding sounding_;
  std::size_t ship_index_;
  double draft_m_, sound_speed_mps_;
  bool stale_;
  std::once_flag once_;
  PingMessages m_;
  std::array<std::shared_ptr<const std::string>, 3> messages_;
  std::mutex mutex_;
  std::array<std::shared_ptr<const std::string>, 8> by_streams_;
};

/// Answers one client frame, the same on TCP and UDP (docs/protocol.md "What a client may send"):
/// the gets of general_request from the device state, continuous_start/_stop, the set requests
/// through apply_settings under the control rule, and ascii_text token=... with the daemon's
/// back-off. Each answer frame goes to `reply`. False when the client has now sent
/// max_wrong_tokens_per_connection wrong tokens: it is to be cut off once its replies are out.
bool handle_ping_request(Hub& hub, ConnectionGate& gate, PingClient& client, const protocol::ping::Frame& f,
                         const std::function<void(std::string)>& reply);

class EchogramUdpServer;
class EchogramSession;

/// The echogram on one endpoint: tcp:// (the stream every client gets, docs/protocol.md
/// "Echogram"), or udp:// (EchogramUdpServer: a Ping device's behaviour, for ping-python and Ping
/// Viewer).
class EchogramTcpServer final : public Publisher {
 public:
  EchogramTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, EchogramLimits limits = {});
  ~EchogramTcpServer();
  void start();
  void stop();
  /// The bound address and port (for udp://, the UDP socket's, as a tcp::endpoint).
  tcp::endpoint local_endpoint() const;
  Hub& hub() { return hub_; }
  const EchogramLimits& limits() const { return limits_; }
  /// Whether a client of this server may change settings without presenting the token.
  bool open_control() const { return open_control_; }
  ConnectionGate& gate() { return *limits_.gate; }
  /// Each ping's frames, encoded once, to every client, unless send_ping_now sent them already.
  void on_ping(const std::shared_ptr<const core::Ping>& p, const core::Sounding& s) override;
  /// A ping's frames to every client now, from any thread: the engine's, as soon as the ping is
  /// drawn and reported (server/pipeline.hpp report_ping), so that they do not wait for the io
  /// thread's hand-back. Its on_ping (the same ping object) then sends nothing. Thread-safe.
  void send_ping_now(PingFrames& frames, const core::Ping* ping);

  /// What the sessions add to, on their threads (folded into hub.out on the io thread).
  struct Totals {
    std::atomic<std::uint64_t> bytes{0}, frames{0}, frames_dropped{0}, protocol_errors{0};
  };
  /// The sessions of one thread: touched on that thread only.
  struct Shard {
    asio::io_context* io = nullptr;
    std::set<std::shared_ptr<EchogramSession>> sessions;
  };

 private:
  friend class EchogramSession;
  /// A session left (on its thread): drops it from its shard, then counts it on the io thread.
  void remove(Shard& shard, const std::shared_ptr<EchogramSession>& s, bool dropped);
  /// A session's requests, on the io thread: answered, and the replies posted back to it.
  void answer(const std::shared_ptr<EchogramSession>& s, std::vector<protocol::ping::Frame> frames);
  /// Gives a connection slot back on the io thread (the gate is the io thread's).
  void release_slot(std::shared_ptr<void> slot);
  void fold_totals();
  void add_session(Shard& shard, tcp::socket socket, std::shared_ptr<void> slot);
  /// One ping's frames to every session, from the calling thread; the deepest queue after it.
  std::size_t fan_out(PingFrames& frames);

  asio::io_context& io_;
  EchogramLimits limits_;
  std::unique_ptr<Listener> listener_;  ///< null for a udp:// endpoint
  Hub& hub_;
  bool open_control_ = false;
  std::vector<std::unique_ptr<Shard>> shards_;
  std::size_t next_shard_ = 0;
  /// Every session, whichever thread owns it: what a ping's fan-out walks. Added and removed on
  /// the owners, read by the thread that has the ping.
  std::mutex list_mutex_;
  std::vector<std::shared_ptr<EchogramSession>> list_;
  bool stopped_ = false;  ///< under list_mutex_: stop() ran, no session is added or sent to
  /// The ping send_ping_now sent (its on_ping skips it), and the deepest queue after it.
  std::atomic<const core::Ping*> sent_ping_{nullptr};
  std::atomic<std::size_t> sent_depth_{0};
  std::size_t open_ = 0;  ///< sessions connected (io thread)
  Totals totals_;
  std::uint64_t folded_bytes_ = 0, folded_frames_ = 0, folded_dropped_ = 0, folded_errors_ = 0;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  ///< for jobs posted to the io thread
  PublisherLifetime lifetime_;  ///< the registration in hub_.publishers: ended by stop()
  std::unique_ptr<EchogramUdpServer> udp_;  ///< set for a udp:// endpoint (no acceptor then)
};

/// A Ping device on UDP, as ping-python's `connect_udp` and Ping Viewer's UDP link expect: it
/// answers every request to the address and port it came from, streams only to senders that sent
/// continuous_start (1400) for 1300 profile, 1308 profile6_t or 30100 echotwin_ping_info, until
/// continuous_stop (1401) or `idle_s` without a datagram from them; answers the ping1d gets
/// (general_request of 1200-1215, 1300) from the device state; applies the set requests like the
/// TCP port (control rule: loopback, or an ascii_text token=... from that sender), with
/// gain_setting as Ping1D's index 0-6. Our private 30100 goes only to a sender that asks for it.
class EchogramUdpServer final : public Publisher {
 public:
  static constexpr double idle_s = 300.0;  ///< a silent sender's streams end after this
  static constexpr std::size_t max_peers = 64;
  EchogramUdpServer(asio::io_context& io, const Endpoint& at, Hub& hub, EchogramLimits limits);
  void start();
  void stop();
  udp::endpoint local_endpoint() const { return socket_.local_endpoint(); }
  /// Each ping to the senders that asked for its streams.
  void on_ping(const std::shared_ptr<const core::Ping>& p, const core::Sounding& s) override;

 private:
  struct Peer {
    double last_heard_s = 0.0;
    PingClient client;  ///< no streams until it asks
  };
  /// The ping datagrams' side, on a writer (or the io thread without writers): a second
  /// descriptor of socket_ (dup), so the datagrams come from the port the requests went to.
  struct Sender {
    explicit Sender(asio::io_context& io) : io(io), socket(io) {}
    asio::io_context& io;
    udp::socket socket;
    std::atomic<std::uint64_t> bytes{0}, frames{0};
  };
  void receive();
  /// A reply, from the io thread's socket.
  void send(const udp::endpoint& to, std::shared_ptr<const std::string> frame);
  void fold_totals();
  /// Forgets senders silent for idle_s (their streams end; they leave echotwin_clients).
  void expire(double now_s);
  /// A peer leaves or changes its streams: keeps hub.out.echogram_clients counting streaming peers.
  void count(bool was_streaming, bool is_streaming);

  udp::socket socket_;
  Hub& hub_;
  EchogramLimits limits_;
  bool open_control_ = false;
  std::map<udp::endpoint, Peer> peers_;
  std::array<char, 2048> buf_{};
  udp::endpoint from_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
  PublisherLifetime lifetime_;  ///< the registration in hub_.publishers: ended by stop()
  std::shared_ptr<Sender> sender_;
  std::uint64_t folded_bytes_ = 0, folded_frames_ = 0;
};

class EchogramSession : public std::enable_shared_from_this<EchogramSession> {
 public:
  EchogramSession(tcp::socket socket, EchogramTcpServer& server, EchogramTcpServer::Shard& shard, std::shared_ptr<void> slot);
  void start();
  /// A ping's frames for the streams it asked for, from any thread: straight to the kernel when
  /// nothing is queued or being written, else queued for the owner (which may discard the oldest
  /// queued ping, counted, or drop the session). Returns its queue depth after (pings queued or
  /// being written, at most EchogramLimits::queue_frames; replies and the rest of a partly sent
  /// ping are not counted).
  std::size_t send_ping(PingFrames& frames);
  void close();
  asio::ip::address address() const { return address_; }

 private:
  friend class EchogramTcpServer;
  void write_next();
  /// Has the owner write the queue, unless a write is in flight or already asked for. Under mutex_.
  void post_write();
  void read();
  /// The io thread's answer to the requests of the last read (on the session's thread).
  void on_answer(std::vector<std::shared_ptr<const std::string>> replies, unsigned streams, bool keep);
  void fail(bool dropped = false);

  tcp::socket socket_;
  EchogramTcpServer& server_;
  EchogramTcpServer::Shard& shard_;
  asio::ip::address address_;
  protocol::ping::FrameDecoder decoder_;
  std::array<char, 2048> read_buf_{};
  /// Guards what a ping's sender on another thread touches: the queue, the flags below, the
  /// streams and the descriptor (close() takes it, so no send is inside a closing descriptor).
  std::mutex mutex_;
  // Pings are droppable; replies are kept.
  ClientQueue<std::shared_ptr<const std::string>> queue_;
  std::shared_ptr<void> slot_;  ///< the gate's count of this connection, given back on close
  bool closed_ = false;
  bool failing_ = false;       ///< the owner has been asked to close it
  bool write_posted_ = false;  ///< the owner has been asked to write the queue
  unsigned streams_ = 0;       ///< the streams every ping sends it (the owner's copy of client_.streams)
  bool close_after_replies_ = false;  ///< too many wrong tokens: close once the replies are written
  /// Rights, wrong tokens and streams: read and written on the io thread only (answer).
  PingClient client_;
};

}  // namespace echotwin::server
