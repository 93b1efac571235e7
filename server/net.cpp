#include "server/net.hpp"

#include <algorithm>
#include <chrono>

#include <spdlog/spdlog.h>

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

NmeaTcpServer::NmeaTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, NmeaTcpLimits limits)
    : acceptor_(io), hub_(hub), limits_(limits) {
  const tcp::endpoint ep(resolve_address(at.address), at.port);
  acceptor_.open(ep.protocol());
  acceptor_.set_option(tcp::acceptor::reuse_address(true));
  acceptor_.bind(ep);
  acceptor_.listen();
}

void NmeaTcpServer::accept() {
  acceptor_.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) {
      boost::system::error_code pec;
      const auto peer = socket.remote_endpoint(pec);
      if (pec || (limits_.max_per_address > 0 && per_address_[peer.address()] >= limits_.max_per_address)) {
        ++hub_.out.connections_refused;
        socket.close(pec);
        accept();
        return;
      }
      auto s = std::make_shared<NmeaSession>(std::move(socket), *this);
      ++per_address_[s->address()];
      sessions_.insert(s);
      ++hub_.out.nmea_clients;
      ++hub_.out.nmea_clients_total;
      spdlog::debug("nmea client {} connected ({} connected)", s->peer(), sessions_.size());
      s->start();
    } else {
      spdlog::warn("nmea accept: {}", ec.message());
    }
    accept();
  });
}

void NmeaTcpServer::stop() {
  boost::system::error_code ec;
  acceptor_.close(ec);
  auto all = sessions_;
  for (auto& s : all) s->close();
  sessions_.clear();
  per_address_.clear();
  hub_.out.nmea_clients = 0;
}

std::size_t NmeaTcpServer::broadcast(std::shared_ptr<const std::string> sentences, std::size_t sentence_count) {
  // Copy: a send may remove its session from the set.
  auto all = sessions_;
  std::size_t deepest = 0;
  for (auto& s : all) {
    s->send(sentences, sentence_count);
    deepest = std::max(deepest, s->queued());
  }
  return deepest;
}

void NmeaTcpServer::remove(const std::shared_ptr<NmeaSession>& s, bool dropped) {
  if (sessions_.erase(s) == 0) return;
  if (auto it = per_address_.find(s->address()); it != per_address_.end() && --it->second == 0) per_address_.erase(it);
  --hub_.out.nmea_clients;
  if (dropped) ++hub_.out.nmea_clients_dropped;
  if (dropped)
    spdlog::warn("nmea client {} dropped: not reading ({} connected)", s->peer(), sessions_.size());
  else
    spdlog::debug("nmea client {} disconnected ({} connected)", s->peer(), sessions_.size());
}

NmeaSession::NmeaSession(tcp::socket socket, NmeaTcpServer& server)
    : socket_(std::move(socket)), server_(server),
      queue_({.capacity = server.limits().queue_buffers, .drop_limit = server.limits().drop_limit}) {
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
      if (ec != asio::error::operation_aborted) {
        self->close();
        self->server_.remove(self, false);
      }
      return;
    }
    self->read_and_discard();
  });
}

void NmeaSession::send(std::shared_ptr<const std::string> buf, std::size_t sentence_count) {
  if (closed_) return;
  auto& out = server_.hub().out;
  switch (queue_.push({std::move(buf), sentence_count})) {
    case QueuePush::queued:
      break;
    case QueuePush::discarded:
      ++out.nmea_buffers_dropped;
      break;
    case QueuePush::over_limit: {
      ++out.nmea_buffers_dropped;
      auto self = shared_from_this();
      close();
      server_.remove(self, true);
      return;
    }
  }
  if (!queue_.writing()) write_next();
}

void NmeaSession::write_next() {
  if (closed_) return;
  const Tick* next = queue_.start_write();
  if (!next) return;
  // The handler holds the buffer: close() empties the queue while the write may be in flight.
  asio::async_write(socket_, asio::buffer(*next->sentences),
                    [self = shared_from_this(), tick = *next](boost::system::error_code ec, std::size_t n) {
                      if (ec) {
                        if (ec != asio::error::operation_aborted) {
                          self->close();
                          self->server_.remove(self, false);
                        }
                        return;
                      }
                      if (self->closed_) return;
                      self->server_.hub().out.nmea_bytes += n;
                      self->server_.hub().out.nmea_sentences += tick.sentence_count;
                      self->queue_.finish_write();
                      self->write_next();
                    });
}

void NmeaSession::close() {
  if (closed_) return;
  closed_ = true;
  boost::system::error_code ec;
  socket_.shutdown(tcp::socket::shutdown_both, ec);
  socket_.close(ec);
  queue_.clear();
}

}  // namespace echotwin::server
