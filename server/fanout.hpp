#pragma once
// The threads that write the clients: the NMEA TCP and echogram sessions (docs/performance.md
// "Fan-out on the cores").
//
// The Hub stays on the one io thread (server/pipeline.hpp's threading contract): the estimator,
// the pings' hand-back, the output ticks, the alarms, HTTP, the consoles and the bus all read and
// write it there, and several of them reach every ship (/metrics, /api/state?ship=, the
// degradation policy, the logbook, a UDP input shared by ships). What grows with the clients is
// the writing: one send() per client per output tick, about 10 us each on loopback, 10^4 a second
// at 100 ships x 100 clients. So the NMEA TCP, echogram and console sessions live on these writer
// threads, each with an io_context of its own, dealt round them (and the io thread) in turn: the
// owner runs a session's reads, its queued asynchronous writes and its close. An NMEA tick is one
// shared, immutable buffer and one list of the ship's clients that the io thread and every writer
// work through together (one post per writer, not per client; each thread takes the next client
// not yet taken), so the io thread, which has the CPU when the tick falls due, starts at once, a
// writer that wakes in time halves the burst, and one that wakes late finds it written. Such a
// send() to a session another thread owns is a non-blocking system call under the session's
// mutex; a client behind is queued for its owner. Nothing of a Hub is touched on a writer: the
// sessions' counters are atomics that the io thread folds into hub.out at each tick, and a session
// that closes gives its connection slot (server/net.hpp ConnectionGate) back on the io thread.

#include <memory>
#include <thread>
#include <vector>

#include <unistd.h>

// Boost 1.74 awaitable.hpp uses std::exchange without <utility> under C++20 (g++ 12).
#include <utility>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>

namespace echotwin::server {

class FanoutPool {
 public:
  /// threads: how many writer threads besides the io thread; 0 = hardware threads - 1 (at least 1).
  explicit FanoutPool(unsigned threads);
  ~FanoutPool();
  FanoutPool(const FanoutPool&) = delete;
  FanoutPool& operator=(const FanoutPool&) = delete;

  std::size_t size() const { return contexts_.size(); }
  boost::asio::io_context& context(std::size_t i) { return *contexts_[i]; }
  /// Starts the writer threads (each runs its context until stop).
  void start();
  /// Stops every context and joins the threads; the sessions' sockets stay open until their
  /// owners are destroyed (after this, on the calling thread). Idempotent.
  void stop();

 private:
  std::vector<std::unique_ptr<boost::asio::io_context>> contexts_;
  std::vector<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> guards_;
  std::vector<std::thread> threads_;
};

/// Moves an accepted socket to another thread's io_context (a writer's): its descriptor, not the
/// Asio object, which belongs to the accepting thread's reactor. then(socket) runs on `to` with the
/// socket there, or with nullptr when it could not be taken over (the descriptor is closed then);
/// it runs either way, so that what it holds (a connection slot) is given back where it belongs.
template <class Then>
void hand_over(boost::asio::ip::tcp::socket socket, boost::asio::io_context& to, Then then) {
  using tcp = boost::asio::ip::tcp;
  boost::system::error_code ec;
  const auto protocol = socket.local_endpoint(ec).protocol();
  const auto fd = ec ? -1 : socket.release(ec);
  boost::asio::post(to, [&to, protocol, fd, failed = ec || fd < 0, then = std::move(then)]() mutable {
    if (failed) return then(static_cast<tcp::socket*>(nullptr));
    tcp::socket moved(to);
    boost::system::error_code aec;
    moved.assign(protocol, fd, aec);
    if (aec) {
      ::close(fd);
      return then(static_cast<tcp::socket*>(nullptr));
    }
    then(&moved);
  });
}

}  // namespace echotwin::server
