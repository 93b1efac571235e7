#include "server/net.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <limits>

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include "server/fanout.hpp"

namespace echotwin::server {

double wall_clock_s() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

asio::ip::address resolve_address(const std::string& a) {
  boost::system::error_code ec;
  auto addr = asio::ip::make_address(a == "localhost" ? "127.0.0.1" : a, ec);
  if (ec) throw std::runtime_error("bad address '" + a + "': " + ec.message());
  return addr;
}

ConnectionGate::ConnectionGate(Options options) : options_(options) {
  if (options_.max_connections == 0) options_.max_connections = default_max_connections();
  reserve();
}

ConnectionGate::~ConnectionGate() { release_reserve(); }

std::size_t ConnectionGate::default_max_connections() {
  rlimit rl{};
  if (getrlimit(RLIMIT_NOFILE, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return 4096;
  const auto soft = static_cast<std::size_t>(rl.rlim_cur);
  const std::size_t room = std::max<std::size_t>(64, soft / 8);
  return soft > room + 16 ? soft - room : 16;
}

void ConnectionGate::release_reserve() {
  if (reserve_fd_ >= 0) ::close(reserve_fd_);
  reserve_fd_ = -1;
}

void ConnectionGate::reserve() {
  if (reserve_fd_ < 0) reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
}

std::shared_ptr<void> ConnectionGate::admit(const void* port, const asio::ip::address& address) {
  if (open_ >= options_.max_connections) {
    ++refused_global;
    return nullptr;
  }
  auto& n = per_address_[{port, address}];
  if (n >= options_.max_per_address) {
    ++refused_per_address;
    return nullptr;
  }
  ++n;
  ++open_;
  // The slot gives both counts back when the connection's last holder lets it go.
  std::weak_ptr<ConnectionGate> gate = weak_from_this();
  // (Its pointer is only a non-null marker; the deleter deletes nothing.)
  return std::shared_ptr<void>(static_cast<void*>(this), [gate, key = std::make_pair(port, address)](void*) {
    auto g = gate.lock();
    if (!g) return;
    --g->open_;
    if (auto it = g->per_address_.find(key); it != g->per_address_.end() && --it->second == 0) g->per_address_.erase(it);
  });
}

struct Listener::State : std::enable_shared_from_this<State> {
  State(asio::io_context& io, std::shared_ptr<ConnectionGate> g, std::string n, std::string r)
      : acceptor(io), timer(io), gate(std::move(g)), name(std::move(n)), refusal(std::move(r)) {}
  tcp::acceptor acceptor;
  asio::steady_timer timer;
  std::shared_ptr<ConnectionGate> gate;
  std::string name;
  std::string refusal;
  OnConnection on_connection;
  std::function<void()> on_refused;
  bool stopped = false;
  double last_log_s = -1e300;
  std::uint64_t unlogged = 0;

  void accept() {
    if (stopped) return;
    acceptor.async_accept([self = shared_from_this()](boost::system::error_code ec, tcp::socket socket) {
      if (ec == asio::error::operation_aborted || self->stopped) return;
      if (ec == asio::error::no_descriptors || ec.value() == ENFILE || ec == asio::error::no_buffer_space ||
          ec == asio::error::no_memory) {
        self->out_of_descriptors(ec);
        return;
      }
      if (ec) {
        // Other accept errors (a peer that reset before we took it) concern that connection only.
        self->log("{} accept: {}", ec.message());
        self->accept();
        return;
      }
      boost::system::error_code pec;
      const auto peer = socket.remote_endpoint(pec);
      auto slot = pec ? nullptr : self->gate->admit(self.get(), peer.address());
      if (!slot) {
        self->refuse(socket);
      } else {
        self->on_connection(std::move(socket), std::move(slot));
      }
      self->accept();
    });
  }

  void refuse(tcp::socket& socket) {
    if (on_refused) on_refused();
    boost::system::error_code ignored;
    if (!refusal.empty()) {
      // Best effort, never waiting: the client learns why instead of seeing a bare close.
      socket.non_blocking(true, ignored);
      socket.write_some(asio::buffer(refusal), ignored);
    }
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
  }

  /// EMFILE and kin: the listening socket stays readable, so accepting again at once would spin.
  /// Shed the newest pending connection on the reserved descriptor (the client sees a close, not a
  /// hang), then wait a little before accepting again.
  void out_of_descriptors(const boost::system::error_code& ec) {
    ++gate->accept_errors;
    gate->release_reserve();
    const int fd = acceptor.native_handle();
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 0) == 1 && (p.revents & POLLIN)) {
      const int c = ::accept4(fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (c >= 0) {
        ::close(c);
        ++gate->shed;
      }
    }
    gate->reserve();
    log("{} accept: {} (pausing; the newest connection shed)", ec.message());
    timer.expires_after(std::chrono::duration_cast<asio::steady_timer::duration>(std::chrono::duration<double>(pause_s)));
    timer.async_wait([self = shared_from_this()](boost::system::error_code e) {
      if (!e) self->accept();
    });
  }

  void log(const char* format, const std::string& what) {
    const double now = wall_clock_s();
    if (now - last_log_s < log_interval_s) {
      ++unlogged;
      return;
    }
    spdlog::warn(fmt::runtime(std::string(format) + " ({} more since the last report)"), name, what, unlogged);
    last_log_s = now;
    unlogged = 0;
  }
};

Listener::Listener(asio::io_context& io, const tcp::endpoint& at, std::shared_ptr<ConnectionGate> gate, std::string name,
                   std::string refusal)
    : state_(std::make_shared<State>(io, std::move(gate), std::move(name), std::move(refusal))) {
  auto& a = state_->acceptor;
  a.open(at.protocol());
  a.set_option(tcp::acceptor::reuse_address(true));
  a.bind(at);
  a.listen();
}

Listener::~Listener() { stop(); }

void Listener::start(OnConnection on_connection, std::function<void()> on_refused) {
  state_->on_connection = std::move(on_connection);
  state_->on_refused = std::move(on_refused);
  state_->stopped = false;
  state_->accept();
}

void Listener::stop() {
  state_->stopped = true;
  boost::system::error_code ec;
  state_->acceptor.close(ec);
  state_->timer.cancel();
}

tcp::endpoint Listener::local_endpoint() const { return state_->acceptor.local_endpoint(); }

UdpInput::UdpInput(asio::io_context& io, const Endpoint& at, Hub& hub, const UdpInputOptions& options)
    : socket_(io), hub_(hub), hubs_{&hub} {
  const auto addr = resolve_address(at.address);
  for (const auto& a : options.allow) allow_.push_back(resolve_address(a));
  multicast_ = addr.is_multicast();
  const udp::endpoint ep(addr, at.port);
  socket_.open(ep.protocol());
  // Several receivers of one -450 group on a host must share the port.
  socket_.set_option(udp::socket::reuse_address(true));
  // Binding to the group address (Linux) keeps datagrams of other groups on the same port out.
  socket_.bind(ep);
  // Bursts (a -450 network at 25 Hz attitude, a log replayed fast) must not overflow the default
  // ~200 kB buffer while the loop is busy; the kernel caps this at net.core.rmem_max.
  boost::system::error_code ignored;
  socket_.set_option(asio::socket_base::receive_buffer_size(4 << 20), ignored);
  if (multicast_) {
    if (addr.is_v4()) {
      const auto iface = options.multicast_interface.empty() ? asio::ip::address_v4::any()
                                                             : resolve_address(options.multicast_interface).to_v4();
      socket_.set_option(asio::ip::multicast::join_group(addr.to_v4(), iface));
    } else {
      socket_.set_option(asio::ip::multicast::join_group(addr.to_v6()));
    }
  }
}

void UdpInput::stop() {
  boost::system::error_code ec;
  socket_.close(ec);
}

bool UdpInput::allowed(const asio::ip::address& a) const {
  if (allow_.empty()) return true;
  for (const auto& x : allow_)
    if (x == a) return true;
  return false;
}

void UdpInput::receive() {
  socket_.async_receive_from(asio::buffer(buffer_), sender_, [this](boost::system::error_code ec, std::size_t n) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) {
      const std::string_view bytes(buffer_.data(), n);
      const std::string from = sender_.address().to_string();
      const double now = wall_clock_s();
      const bool ok = allowed(sender_.address());
      for (Hub* h : hubs_) {
        if (ok)
          h->ingest.on_datagram(bytes, now, from);
        else
          h->ingest.on_refused(bytes, protocol::ParseError::source_not_allowed, now, from);
      }
    }
    // Any other receive error (e.g. ICMP-induced) is transient on UDP: keep listening.
    receive();
  });
}

namespace {
std::shared_ptr<ConnectionGate> gate_or_own(const std::shared_ptr<ConnectionGate>& g, std::size_t max_per_address) {
  if (g) return g;
  ConnectionGate::Options o;
  o.max_per_address = max_per_address > 0 ? max_per_address : std::numeric_limits<std::size_t>::max();
  return std::make_shared<ConnectionGate>(o);
}
}  // namespace

NmeaTcpServer::NmeaTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, NmeaTcpLimits limits)
    : io_(io), limits_(std::move(limits)),
      listener_(io, tcp::endpoint(resolve_address(at.address), at.port), gate_or_own(limits_.gate, limits_.max_per_address),
                "nmea"),
      hub_(hub) {
  // Shard 0 is the io thread's own: its share of the clients is written at once, while the
  // writers, woken by their job, take theirs (on a machine short of CPU a woken thread may wait
  // for one; the io thread, running the tick, has it).
  shards_.push_back(std::make_unique<Shard>());
  shards_.back()->io = &io_;
  for (std::size_t i = 0; limits_.fanout && i < limits_.fanout->size(); ++i) {
    shards_.push_back(std::make_unique<Shard>());
    shards_.back()->io = &limits_.fanout->context(i);
  }
}

NmeaTcpServer::~NmeaTcpServer() { *alive_ = false; }

void NmeaTcpServer::start() {
  listener_.start(
      [this](tcp::socket socket, std::shared_ptr<void> slot) {
        ++hub_.out.nmea_clients;
        ++hub_.out.nmea_clients_total;
        Shard& shard = *shards_[next_shard_++ % shards_.size()];
        if (shard.io == &io_) {
          auto s = std::make_shared<NmeaSession>(std::move(socket), *this, shard, std::move(slot));
          shard.sessions.insert(s);
          {
            const std::lock_guard lock(list_mutex_);
            list_.push_back(s);
          }
          spdlog::debug("nmea client {} connected ({} connected)", s->peer(), hub_.out.nmea_clients);
          s->start();
          return;
        }
        hand_over(std::move(socket), *shard.io, [this, &shard, slot = std::move(slot)](tcp::socket* moved) mutable {
          if (!moved) {
            release_slot(std::move(slot));
            // Counted as connected on the io thread above: it left at once.
            asio::dispatch(io_, [this, alive = std::weak_ptr<bool>(alive_)] {
              if (const auto a = alive.lock(); a && *a && hub_.out.nmea_clients > 0) --hub_.out.nmea_clients;
            });
            return;
          }
          auto s = std::make_shared<NmeaSession>(std::move(*moved), *this, shard, std::move(slot));
          shard.sessions.insert(s);
          {
            const std::lock_guard lock(list_mutex_);
            list_.push_back(s);
          }
          spdlog::debug("nmea client {} connected", s->peer());
          s->start();
        });
      },
      [this] { ++hub_.out.connections_refused; });
}

void NmeaTcpServer::stop() {
  listener_.stop();
  {
    const std::lock_guard lock(list_mutex_);
    list_.clear();
  }
  for (auto& sh : shards_) {
    asio::dispatch(*sh->io, [shard = sh.get()] {
      auto all = shard->sessions;
      for (auto& s : all) s->close();
      shard->sessions.clear();
    });
  }
  hub_.out.nmea_clients = 0;
}

void NmeaTcpServer::fold_totals() {
  // Relaxed: each is a count on its own; the io thread only needs them to arrive eventually.
  const auto bytes = totals_.bytes.load(std::memory_order_relaxed);
  const auto sentences = totals_.sentences.load(std::memory_order_relaxed);
  const auto dropped = totals_.buffers_dropped.load(std::memory_order_relaxed);
  hub_.out.nmea_bytes += bytes - folded_bytes_;
  hub_.out.nmea_sentences += sentences - folded_sentences_;
  hub_.out.nmea_buffers_dropped += dropped - folded_dropped_;
  folded_bytes_ = bytes;
  folded_sentences_ = sentences;
  folded_dropped_ = dropped;
}

namespace {
/// One output tick's clients, worked through by every thread that runs it: each takes the next
/// client not yet taken (the io thread at once, each writer when it wakes).
struct NmeaTickJob {
  std::uint64_t number = 0;
  // Weak: a job still queued on a writer when the daemon stops must not keep a session (and the
  // connection slot it holds of the server's gate) alive past its server.
  std::vector<std::weak_ptr<NmeaSession>> sessions;
  std::shared_ptr<const std::string> sentences;
  std::size_t sentence_count = 0;
  std::atomic<std::size_t> next{0};
  std::shared_ptr<std::atomic<std::size_t>> deepest = std::make_shared<std::atomic<std::size_t>>(0);

  void run() {
    std::size_t d = 0;
    for (std::size_t i; (i = next.fetch_add(1, std::memory_order_relaxed)) < sessions.size();) {
      const auto s = sessions[i].lock();
      if (!s) continue;  // it left since the tick began
      d = std::max(d, s->send(number, sentences, sentence_count));
    }
    auto seen = deepest->load(std::memory_order_relaxed);
    while (d > seen && !deepest->compare_exchange_weak(seen, d, std::memory_order_relaxed)) {
    }
  }
};
}  // namespace

std::size_t NmeaTcpServer::broadcast(std::shared_ptr<const std::string> sentences, std::size_t sentence_count) {
  fold_totals();
  auto job = std::make_shared<NmeaTickJob>();
  {
    const std::lock_guard lock(list_mutex_);
    job->sessions.assign(list_.begin(), list_.end());
  }
  job->number = last_tick_number_.load(std::memory_order_relaxed) + 1;  // written on this thread only
  job->sentences = std::move(sentences);
  job->sentence_count = sentence_count;
  {
    const std::lock_guard lock(recent_mutex_);
    recent_[job->number % recent_ticks] = {job->number, job->sentences, sentence_count};
  }
  last_tick_number_.store(job->number, std::memory_order_relaxed);
  // The writers are asked to help first, so that one that wakes while this thread writes takes
  // clients off the same list; with a single client there is nothing to share.
  if (job->sessions.size() > 1)
    for (std::size_t i = 1; i < shards_.size(); ++i) asio::post(*shards_[i]->io, [job] { job->run(); });
  job->run();
  fold_totals();  // what the sends on this thread counted
  std::size_t deepest = job->deepest->load(std::memory_order_relaxed);
  if (last_deepest_) deepest = std::max(deepest, last_deepest_->load(std::memory_order_relaxed));
  last_deepest_ = job->deepest;
  return deepest;
}

std::vector<NmeaTcpServer::RecentTick> NmeaTcpServer::ticks_between(std::uint64_t after, std::uint64_t before) {
  std::vector<RecentTick> out;
  const std::lock_guard lock(recent_mutex_);
  for (std::uint64_t n = after + 1; n < before; ++n)
    if (const auto& t = recent_[n % recent_ticks]; t.number == n) out.push_back(t);
  return out;
}

void NmeaTcpServer::release_slot(std::shared_ptr<void> slot) {
  if (!slot) return;
  asio::dispatch(io_, [slot = std::move(slot)]() mutable { slot.reset(); });
}

void NmeaTcpServer::remove(Shard& shard, const std::shared_ptr<NmeaSession>& s, bool dropped) {
  if (shard.sessions.erase(s) == 0) return;
  {
    const std::lock_guard lock(list_mutex_);
    if (const auto it = std::find(list_.begin(), list_.end(), s); it != list_.end()) {
      *it = std::move(list_.back());
      list_.pop_back();
    }
  }
  if (dropped)
    spdlog::warn("nmea client {} dropped: not reading", s->peer());
  else
    spdlog::debug("nmea client {} disconnected", s->peer());
  asio::dispatch(io_, [this, dropped, alive = std::weak_ptr<bool>(alive_)] {
    const auto a = alive.lock();
    if (!a || !*a) return;
    if (hub_.out.nmea_clients > 0) --hub_.out.nmea_clients;
    if (dropped) ++hub_.out.nmea_clients_dropped;
  });
}

NmeaSession::NmeaSession(tcp::socket socket, NmeaTcpServer& server, NmeaTcpServer::Shard& shard, std::shared_ptr<void> slot)
    : socket_(std::move(socket)), server_(server), shard_(shard),
      queue_({.capacity = server.limits().queue_buffers, .drop_limit = server.limits().drop_limit}),
      slot_(std::move(slot)) {
  // Its first tick is the next one (a catch-up never sends it ticks from before it came).
  last_tick_ = server.last_tick_number_.load(std::memory_order_relaxed);
  boost::system::error_code ec;
  auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
  if (!ec) address_ = ep.address();
  socket_.set_option(tcp::no_delay(true), ec);
  // A fixed send buffer, so that the queue limits, not the kernel's autotuning (megabytes on
  // loopback), decide when a client that stopped reading is dropped. NMEA is a few hundred bytes
  // a second: 16 KiB covers any link's bandwidth-delay product many times over.
  if (const auto b = server.limits().send_buffer_bytes; b > 0)
    socket_.set_option(asio::socket_base::send_buffer_size(static_cast<int>(b)), ec);
}

void NmeaSession::start() { read_and_discard(); }

void NmeaSession::read_and_discard() {
  // Clients may write (gpsd without -b sends probe strings); we read and ignore it, and learn of
  // the disconnect this way.
  socket_.async_read_some(asio::buffer(discard_), [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
    if (ec) {
      if (ec != asio::error::operation_aborted) self->fail(false);
      return;
    }
    self->read_and_discard();
  });
}

std::size_t NmeaSession::send(std::uint64_t number, std::shared_ptr<const std::string> buf, std::size_t sentence_count) {
  std::unique_lock lock(mutex_);
  if (closed_ || failing_) return 0;
  if (number <= last_tick_) return queue_.droppable();
  if (number > last_tick_ + 1) {
    // A thread took this client for an older tick and has not sent it yet: those ticks first (the
    // stalled thread finds them sent and skips them); one no longer kept counts as discarded.
    const auto missed = server_.ticks_between(last_tick_, number);
    const auto lost = number - last_tick_ - 1 - missed.size();
    if (lost > 0) server_.totals_.buffers_dropped.fetch_add(lost, std::memory_order_relaxed);
    for (const auto& t : missed)
      if (!deliver(lock, t.sentences, t.sentence_count)) return 0;
  }
  last_tick_ = number;
  return deliver(lock, std::move(buf), sentence_count) ? queue_.droppable() : 0;
}

bool NmeaSession::deliver(std::unique_lock<std::mutex>& lock, std::shared_ptr<const std::string> buf,
                          std::size_t sentence_count) {
  auto& totals = server_.totals_;
  // Asks the owner to close the session (its socket's asynchronous operations are the owner's).
  auto fail_on_owner = [&](bool dropped) {
    failing_ = true;
    lock.unlock();
    asio::post(*shard_.io, [weak = weak_from_this(), dropped] {
      if (const auto self = weak.lock()) self->fail(dropped);
    });
    return false;
  };
  bool rest = false;  // part of it went: the rest is queued, kept
  if (queue_.empty()) {
    // Nothing queued, nothing in flight: straight to the kernel. MSG_DONTWAIT: never blocks,
    // whatever the descriptor's mode; MSG_NOSIGNAL: a client gone is an error here, not SIGPIPE.
    const ssize_t n = ::send(socket_.native_handle(), buf->data(), buf->size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(buf->size())) {
      totals.bytes.fetch_add(buf->size(), std::memory_order_relaxed);
      totals.sentences.fetch_add(sentence_count, std::memory_order_relaxed);
      return true;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return fail_on_owner(false);
    if (n > 0) {
      // Part of it went: the rest is what the client must get next, never discarded (the stream
      // stays whole: a sentence cut in two would run into the next).
      totals.bytes.fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
      queue_.push_kept({std::make_shared<const std::string>(buf->substr(static_cast<std::size_t>(n))), sentence_count});
      rest = true;
    }
  }
  if (!rest) {
    switch (queue_.push({std::move(buf), sentence_count})) {
      case QueuePush::queued:
        break;
      case QueuePush::discarded:
        totals.buffers_dropped.fetch_add(1, std::memory_order_relaxed);
        break;
      case QueuePush::over_limit:
        totals.buffers_dropped.fetch_add(1, std::memory_order_relaxed);
        return fail_on_owner(true);
    }
  }
  if (queue_.writing() || write_posted_) return true;
  write_posted_ = true;
  // Posted, not run here: the lock is the caller's (a catch-up may deliver more after this).
  asio::post(*shard_.io, [weak = weak_from_this()] {
    if (const auto self = weak.lock()) self->write_next();
  });
  return true;
}

void NmeaSession::fail(bool dropped) {
  auto self = shared_from_this();
  close();
  server_.remove(shard_, self, dropped);
}

void NmeaSession::write_next() {
  std::unique_lock lock(mutex_);
  write_posted_ = false;
  if (closed_ || queue_.writing()) return;
  // Every tick queued (up to write_batch) in one gather write: a client that fell behind catches
  // up in one system call.
  const std::size_t n = queue_.start_write_batch(std::max<std::size_t>(1, server_.limits().write_batch));
  if (n == 0) return;
  // The handler holds the buffers: close() empties the queue while the write may be in flight.
  std::vector<std::shared_ptr<const std::string>> held;
  std::vector<asio::const_buffer> buffers;
  held.reserve(n);
  buffers.reserve(n);
  std::size_t sentences = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Tick& t = queue_.in_flight(i);
    held.push_back(t.sentences);
    buffers.push_back(asio::buffer(*t.sentences));
    sentences += t.sentence_count;
  }
  lock.unlock();
  // No other thread sends while the queue holds these (send() queues behind them).
  asio::async_write(socket_, buffers,
                    [self = shared_from_this(), held = std::move(held), sentences](boost::system::error_code ec, std::size_t bytes) {
                      if (ec) {
                        if (ec != asio::error::operation_aborted) self->fail(false);
                        return;
                      }
                      std::unique_lock lock(self->mutex_);
                      if (self->closed_) return;
                      auto& totals = self->server_.totals_;
                      totals.bytes.fetch_add(bytes, std::memory_order_relaxed);
                      totals.sentences.fetch_add(sentences, std::memory_order_relaxed);
                      self->queue_.finish_write();
                      const bool more = !self->queue_.empty();
                      lock.unlock();
                      if (more) self->write_next();
                    });
}

void NmeaSession::close() {
  std::shared_ptr<void> slot;
  {
    // Under the mutex: no send() is inside the descriptor while it closes.
    const std::lock_guard lock(mutex_);
    if (closed_) return;
    closed_ = true;
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
    queue_.clear();
    slot = std::move(slot_);
  }
  server_.release_slot(std::move(slot));
}

}  // namespace echotwin::server
