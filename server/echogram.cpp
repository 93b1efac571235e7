#include "server/echogram.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "protocol/ping/messages.hpp"
#include "server/fanout.hpp"

namespace echotwin::server {

namespace ping = protocol::ping;

namespace {

// The displayed-Sv window the u8/u16 samples are scaled into (dB re 1 m^-1, engine.hpp): the
// console palette's default span.
constexpr double min_level_db = -90.0;
constexpr double max_level_db = -10.0;

std::uint32_t mm(double m) {
  if (!std::isfinite(m) || m <= 0.0) return 0;
  return static_cast<std::uint32_t>(std::min(std::lround(m * 1000.0), 4000000000L));
}

}  // namespace

std::string encode_ping_frames(const core::Ping& p, const core::Sounding& s, std::size_t ship_index,
                               double transducer_draft_m, double sound_speed_mps, bool input_stale) {
  auto m = encode_ping_messages(p, s, ship_index, transducer_draft_m, sound_speed_mps, input_stale);
  return m.profile + m.profile6 + m.info;
}

PingMessages encode_ping_messages(const core::Ping& p, const core::Sounding& s, std::size_t ship_index,
                                  double transducer_draft_m, double sound_speed_mps, bool input_stale) {
  const auto& ch = p.settings;
  const bool depth = s.depth_below_transducer_m.has_value();
  const double d = depth ? *s.depth_below_transducer_m : 0.0;
  const auto number = static_cast<std::uint32_t>(p.number);
  ping::Profile pr;
  pr.distance_mm = depth ? mm(d) : 0;
  // Detection's confidence (core/detection: peak strength and agreement with the track); a chart
  // sounding (no engine linked) is as certain as the chart: 100.
  const auto confidence_pct = static_cast<std::uint16_t>(
      !depth ? 0 : s.detected ? std::clamp(std::lround(100.0 * s.confidence), 0L, 100L) : 100L);
  pr.confidence_pct = confidence_pct;
  pr.transmit_duration_us = static_cast<std::uint16_t>(std::clamp(std::lround(ch.pulse_length_s * 1e6), 0L, 65535L));
  pr.ping_number = number;
  pr.scan_start_mm = mm(ch.shift_m);
  pr.scan_length_mm = mm(ch.range_m);
  // Ping1D's gain_setting is an index 0-6 into its own gain table (ping1d.json); ours is 0-9
  // (docs/protocol.md "Gain"): a client that shows or sets it by Ping1D's table reads the index.
  pr.gain_setting = ping::ping1d_gain_index(ch.gain);
  pr.profile_data.reserve(p.samples_db.size());
  for (float v : p.samples_db) pr.profile_data.push_back(ping::scale_power_u8(v, min_level_db, max_level_db));

  ping::Profile6 p6;
  p6.ping_number = number;
  p6.start_mm = mm(ch.shift_m);
  p6.length_mm = mm(ch.range_m);
  p6.start_ping_hz = p6.end_ping_hz = static_cast<std::uint32_t>(std::lround(ch.frequency_hz));
  // The rate at which the samples cover the range in two-way time.
  const double sample_hz = p.range_step_m > 0.0 ? ch.sound_speed_setting_mps / (2.0 * p.range_step_m) : 0.0;
  p6.adc_sample_hz = static_cast<std::uint32_t>(std::lround(sample_hz));
  const double day_ms = std::fmod(p.t_s, 86400.0) * 1000.0;
  p6.timestamp_msec = static_cast<std::uint32_t>(std::max(0.0, day_ms));
  p6.pulse_duration_sec = static_cast<float>(ch.pulse_length_s);
  p6.analog_gain = static_cast<float>(ch.gain);
  p6.max_pwr_db = static_cast<float>(max_level_db);
  p6.min_pwr_db = static_cast<float>(min_level_db);
  p6.this_ping_depth_m = depth ? static_cast<float>(d) : 0.0f;
  p6.smooth_depth_m = p6.this_ping_depth_m;
  p6.ping_depth_measurement_confidence = static_cast<std::uint8_t>(confidence_pct);
  p6.smoothed_depth_measurement_confidence = p6.ping_depth_measurement_confidence;
  p6.gain_index = static_cast<std::uint8_t>(std::clamp(ch.gain, 0, 255));
  p6.pwr_results.reserve(p.samples_db.size());
  for (float v : p.samples_db) p6.pwr_results.push_back(ping::scale_power_u16(v, min_level_db, max_level_db));

  ping::PingInfo pi;
  pi.ping_number = number;
  pi.ship_index = static_cast<std::uint8_t>(std::min<std::size_t>(ship_index, 255));
  pi.channel = 0;
  pi.flags = static_cast<std::uint8_t>((depth ? ping::PingInfo::flag_depth_valid : 0) |
                                       (s.shallow_alarm ? ping::PingInfo::flag_shallow_alarm : 0) |
                                       (input_stale ? ping::PingInfo::flag_input_stale : 0) |
                                       (p.samples_db.empty() ? 0 : ping::PingInfo::flag_samples) |
                                       (s.input_gap ? ping::PingInfo::flag_input_gap : 0));
  pi.t_s = p.t_s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  pi.lat_deg = s.position ? p.transducer.lat_deg : nan;
  pi.lon_deg = s.position ? p.transducer.lon_deg : nan;
  pi.heading_deg = 0.0f;
  pi.roll_deg = static_cast<float>(p.roll_deg);
  pi.pitch_deg = static_cast<float>(p.pitch_deg);
  pi.heave_m = static_cast<float>(p.heave_m);
  pi.frequency_hz = static_cast<float>(ch.frequency_hz);
  pi.sound_speed_mps = static_cast<float>(sound_speed_mps);
  pi.transducer_draft_m = static_cast<float>(transducer_draft_m);
  pi.range_m = static_cast<float>(ch.range_m);
  pi.shift_m = static_cast<float>(ch.shift_m);
  pi.depth_below_transducer_m = depth ? static_cast<float>(d) : std::numeric_limits<float>::quiet_NaN();
  pi.sediment = s.sediment;

  const auto src = ping::daemon_device_id;
  return {ping::encode_frame(ping::id::profile, ping::encode(pr), src),
          ping::encode_frame(ping::id::profile6_t, ping::encode(p6), src),
          ping::encode_frame(ping::id::echotwin_ping_info, ping::encode(pi), src)};
}

namespace {

/// The device has fixed range scales: the smallest that covers the asked length (else the largest).
double pick_range_scale(const Hub& hub, double want_m) {
  const auto& scales = hub.scene.device.range_scales_m;
  double pick = scales.empty() ? want_m : scales.back();
  for (double r : scales)
    if (r + 1e-9 >= want_m) {
      pick = r;
      break;
    }
  return pick;
}

}  // namespace

EchogramTcpServer::~EchogramTcpServer() { *alive_ = false; }

tcp::endpoint EchogramTcpServer::local_endpoint() const {
  if (udp_) return tcp::endpoint(udp_->local_endpoint().address(), udp_->local_endpoint().port());
  return listener_->local_endpoint();
}

namespace {
EchogramLimits with_gate(EchogramLimits l) {
  if (!l.gate) l.gate = std::make_shared<ConnectionGate>(ConnectionGate::Options{0, l.max_per_address});
  return l;
}
}  // namespace

EchogramTcpServer::EchogramTcpServer(asio::io_context& io, const Endpoint& at, Hub& hub, EchogramLimits limits)
    : io_(io), limits_(with_gate(std::move(limits))), hub_(hub) {
  if (at.scheme == "udp") {
    udp_ = std::make_unique<EchogramUdpServer>(io, at, hub, limits_);
    return;
  }
  // DESIGN §6: only 127.0.0.1 and ::1 open control without the token (http_console.hpp).
  const auto addr = resolve_address(at.address);
  open_control_ = is_open_control_address(addr.to_string());
  listener_ = std::make_unique<Listener>(io, tcp::endpoint(addr, at.port), limits_.gate, "echogram");
  // The writers only, when there are any: the io thread's time goes to the ticks and the pings.
  for (std::size_t i = 0; limits_.fanout && i < limits_.fanout->size(); ++i) {
    shards_.push_back(std::make_unique<Shard>());
    shards_.back()->io = &limits_.fanout->context(i);
  }
  if (shards_.empty()) {
    shards_.push_back(std::make_unique<Shard>());
    shards_.back()->io = &io_;
  }
}

void EchogramTcpServer::start() {
  if (udp_) return udp_->start();
  hub_.publishers.add(lifetime_.of(this));
  listener_->start(
      [this](tcp::socket socket, std::shared_ptr<void> slot) {
        ++open_;
        ++hub_.out.echogram_clients;
        ++hub_.out.echogram_clients_total;
        Shard& shard = *shards_[next_shard_++ % shards_.size()];
        if (shard.io == &io_) return add_session(shard, std::move(socket), std::move(slot));
        hand_over(std::move(socket), *shard.io, [this, &shard, slot = std::move(slot)](tcp::socket* moved) mutable {
          if (moved) return add_session(shard, std::move(*moved), std::move(slot));
          release_slot(std::move(slot));
          // Counted as connected on the io thread: it left at once.
          asio::dispatch(io_, [this, alive = std::weak_ptr<bool>(alive_)] {
            const auto a = alive.lock();
            if (!a || !*a) return;
            if (open_ > 0) --open_;
            if (hub_.out.echogram_clients > 0) --hub_.out.echogram_clients;
          });
        });
      },
      [this] { ++hub_.out.connections_refused; });
}

void EchogramTcpServer::add_session(Shard& shard, tcp::socket socket, std::shared_ptr<void> slot) {
  auto s = std::make_shared<EchogramSession>(std::move(socket), *this, shard, std::move(slot));
  shard.sessions.insert(s);
  {
    const std::lock_guard lock(list_mutex_);
    if (!stopped_) list_.push_back(s);
  }
  s->start();
}

void EchogramTcpServer::fold_totals() {
  // Relaxed: each is a count on its own; the io thread only needs them to arrive eventually.
  const auto bytes = totals_.bytes.load(std::memory_order_relaxed);
  const auto frames = totals_.frames.load(std::memory_order_relaxed);
  const auto dropped = totals_.frames_dropped.load(std::memory_order_relaxed);
  const auto errors = totals_.protocol_errors.load(std::memory_order_relaxed);
  auto& out = hub_.out;
  out.echogram_bytes += bytes - folded_bytes_;
  out.echogram_frames += frames - folded_frames_;
  out.echogram_frames_dropped += dropped - folded_dropped_;
  out.client_protocol_errors += errors - folded_errors_;
  folded_bytes_ = bytes;
  folded_frames_ = frames;
  folded_dropped_ = dropped;
  folded_errors_ = errors;
}

void EchogramTcpServer::on_ping(const std::shared_ptr<const core::Ping>& p, const core::Sounding& s) {
  fold_totals();
  // Sent from the engine's thread already (send_ping_now): that ping happened before its hand-back.
  if (const core::Ping* sent = p.get(); sent && sent_ping_.compare_exchange_strong(sent, nullptr, std::memory_order_acquire)) {
    hub_.out.echogram_queue_depth_max = sent_depth_.load(std::memory_order_relaxed);
    return;
  }
  if (open_ == 0) return;
  auto frames = std::make_shared<PingFrames>(p, s, hub_.ship_index, hub_.scene.transducer.draft_m,
                                             hub_.scene.device.sound_speed_mps, hub_.input_alarm.active);
  hub_.out.echogram_queue_depth_max = fan_out(*frames);
  fold_totals();  // what the sends on this thread counted
}

void EchogramTcpServer::send_ping_now(PingFrames& frames, const core::Ping* ping) {
  sent_depth_.store(fan_out(frames), std::memory_order_relaxed);
  sent_ping_.store(ping, std::memory_order_release);
}

std::size_t EchogramTcpServer::fan_out(PingFrames& frames) {
  std::vector<std::shared_ptr<EchogramSession>> to;
  {
    const std::lock_guard lock(list_mutex_);
    if (stopped_) return 0;
    to = list_;
  }
  if (to.empty()) return 0;
  frames.messages();  // encoded once, here, before any session's lock is taken
  std::size_t deepest = 0;
  for (const auto& session : to) deepest = std::max(deepest, session->send_ping(frames));
  return deepest;
}

void EchogramTcpServer::stop() {
  if (udp_) return udp_->stop();
  lifetime_.end();
  listener_->stop();
  {
    const std::lock_guard lock(list_mutex_);
    stopped_ = true;
    list_.clear();
  }
  for (auto& sh : shards_) {
    asio::dispatch(*sh->io, [shard = sh.get()] {
      auto all = shard->sessions;
      for (auto& s : all) s->close();
      shard->sessions.clear();
    });
  }
  fold_totals();
  open_ = 0;
  hub_.out.echogram_clients = 0;
}

void EchogramTcpServer::release_slot(std::shared_ptr<void> slot) {
  if (!slot) return;
  asio::dispatch(io_, [slot = std::move(slot)]() mutable { slot.reset(); });
}

void EchogramTcpServer::remove(Shard& shard, const std::shared_ptr<EchogramSession>& s, bool dropped) {
  if (shard.sessions.erase(s) == 0) return;
  {
    const std::lock_guard lock(list_mutex_);
    if (const auto it = std::find(list_.begin(), list_.end(), s); it != list_.end()) {
      *it = std::move(list_.back());
      list_.pop_back();
    }
  }
  if (dropped) spdlog::warn("echogram client {} dropped: not reading", s->address().to_string());
  asio::dispatch(io_, [this, dropped, alive = std::weak_ptr<bool>(alive_)] {
    const auto a = alive.lock();
    if (!a || !*a) return;
    fold_totals();  // what it counted before it left (a protocol error) shows at once
    if (open_ > 0) --open_;
    if (hub_.out.echogram_clients > 0) --hub_.out.echogram_clients;
    if (dropped) ++hub_.out.echogram_clients_dropped;
  });
}

void EchogramTcpServer::answer(const std::shared_ptr<EchogramSession>& s, std::vector<ping::Frame> frames) {
  std::vector<std::shared_ptr<const std::string>> replies;
  bool keep = true;
  for (const auto& f : frames) {
    keep = handle_ping_request(hub_, gate(), s->client_, f,
                               [&](std::string frame) { replies.push_back(std::make_shared<const std::string>(std::move(frame))); });
    // Too many wrong tokens: the nack is the last reply; the frames after it are not answered.
    if (!keep) break;
  }
  asio::dispatch(*s->shard_.io, [s, replies = std::move(replies), streams = s->client_.streams, keep]() mutable {
    s->on_answer(std::move(replies), streams, keep);
  });
}

EchogramSession::EchogramSession(tcp::socket socket, EchogramTcpServer& server, EchogramTcpServer::Shard& shard,
                                 std::shared_ptr<void> slot)
    : socket_(std::move(socket)), server_(server), shard_(shard), decoder_(server.limits().max_request_bytes),
      queue_({.capacity = server.limits().queue_frames, .drop_limit = server.limits().drop_limit}), slot_(std::move(slot)) {
  boost::system::error_code ec;
  auto ep = socket_.remote_endpoint(ec);
  if (!ec) address_ = ep.address();
  socket_.set_option(tcp::no_delay(true), ec);
  if (const auto b = server.limits().send_buffer_bytes; b > 0)
    socket_.set_option(asio::socket_base::send_buffer_size(static_cast<int>(b)), ec);
  // Set here, before any request: the io thread reads and writes it from the first answer on.
  client_.address = address_.to_string();
  client_.authorised = server.open_control();
  client_.streams = PingClient::stream_profile | PingClient::stream_profile6;
  streams_ = client_.streams;
}

void EchogramSession::start() { read(); }

void EchogramSession::close() {
  std::shared_ptr<void> slot;
  {
    // Under the mutex: no send_ping() is inside the descriptor while it closes.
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

void EchogramSession::fail(bool dropped) {
  auto self = shared_from_this();
  close();
  server_.remove(shard_, self, dropped);
}

std::size_t EchogramSession::send_ping(PingFrames& frames) {
  std::unique_lock lock(mutex_);
  if (closed_ || failing_ || close_after_replies_) return 0;
  const unsigned k = streams_ & 7u;
  if (k == 0) return queue_.droppable();
  auto buf = frames.for_streams(k);
  auto& totals = server_.totals_;
  // Asks the owner to close the session (its socket's asynchronous operations are the owner's).
  auto fail_on_owner = [&](bool dropped) {
    failing_ = true;
    lock.unlock();
    asio::post(*shard_.io, [weak = weak_from_this(), dropped] {
      if (const auto self = weak.lock()) self->fail(dropped);
    });
    return std::size_t{0};
  };
  if (queue_.empty()) {
    // Nothing queued, nothing in flight: straight to the kernel from this thread (MSG_DONTWAIT:
    // never blocks; MSG_NOSIGNAL: a client gone is an error here, not SIGPIPE).
    const ssize_t n = ::send(socket_.native_handle(), buf->data(), buf->size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(buf->size())) {
      totals.bytes.fetch_add(buf->size(), std::memory_order_relaxed);
      totals.frames.fetch_add(1, std::memory_order_relaxed);
      return 0;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return fail_on_owner(false);
    if (n > 0) {
      // Part of the ping went: the rest is what the client must get next, never discarded.
      totals.bytes.fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
      totals.frames.fetch_add(1, std::memory_order_relaxed);
      queue_.push_kept(std::make_shared<const std::string>(buf->substr(static_cast<std::size_t>(n))));
      post_write();
      return queue_.droppable();
    }
  }
  switch (queue_.push(std::move(buf))) {
    case QueuePush::queued:
      break;
    case QueuePush::discarded:
      totals.frames_dropped.fetch_add(1, std::memory_order_relaxed);
      break;
    case QueuePush::over_limit:
      totals.frames_dropped.fetch_add(1, std::memory_order_relaxed);
      return fail_on_owner(true);
  }
  post_write();
  return queue_.droppable();
}

void EchogramSession::post_write() {
  // Under the mutex. Posted, not run here: this may be any thread, and the writes are the owner's.
  if (queue_.writing() || write_posted_) return;
  write_posted_ = true;
  asio::post(*shard_.io, [weak = weak_from_this()] {
    if (const auto self = weak.lock()) self->write_next();
  });
}

void EchogramSession::write_next() {
  std::unique_lock lock(mutex_);
  write_posted_ = false;
  if (closed_ || queue_.writing()) return;
  const auto* next = queue_.start_write();
  if (!next) {
    // Its last reply (the nack of a wrong token) is out: end the session.
    if (close_after_replies_) {
      lock.unlock();
      fail();
    }
    return;
  }
  auto data = *next;
  lock.unlock();
  // No other thread sends while the queue holds it (send_ping() queues behind it). The handler
  // holds the buffer: close() empties the queue while the write may be in flight.
  asio::async_write(socket_, asio::buffer(*data), [self = shared_from_this(), data](boost::system::error_code ec, std::size_t n) {
    if (ec) {
      if (ec != asio::error::operation_aborted) self->fail();
      return;
    }
    {
      const std::lock_guard lock(self->mutex_);
      if (self->closed_) return;
      auto& totals = self->server_.totals_;
      totals.bytes.fetch_add(n, std::memory_order_relaxed);
      // A ping, not a reply.
      if (self->queue_.finish_write()) totals.frames.fetch_add(1, std::memory_order_relaxed);
    }
    self->write_next();
  });
}

void EchogramSession::read() {
  socket_.async_read_some(asio::buffer(read_buf_), [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
    if (ec) {
      if (ec != asio::error::operation_aborted) self->fail();
      return;
    }
    self->decoder_.feed(std::string_view(self->read_buf_.data(), n));
    auto errors = [&] {
      return self->decoder_.errors(ping::FrameError::too_long) + self->decoder_.errors(ping::FrameError::bad_checksum);
    };
    const auto before = errors();
    std::vector<ping::Frame> frames;
    while (auto f = self->decoder_.next()) frames.push_back(std::move(*f));
    auto& totals = self->server_.totals_;
    totals.protocol_errors.fetch_add(errors() - before, std::memory_order_relaxed);
    // A viewer has nothing to send but small requests: a message over the size limit, more than
    // 16 bad frames or 4 KiB of bytes that never frame close the session (what came before is
    // still answered, as it always was; the replies find the session closed).
    const bool bad = self->decoder_.errors(ping::FrameError::too_long) > 0 || errors() > 16 ||
                     self->decoder_.skipped_bytes() > 4096;
    const bool asked = !frames.empty();
    if (asked) {
      // The Hub answers, on the io thread; nothing more is read until the answer is back, so the
      // requests stay in order and a client cannot queue them faster than they are answered.
      asio::post(self->server_.io_, [self, frames = std::move(frames), alive = std::weak_ptr<bool>(self->server_.alive_)]() mutable {
        if (const auto a = alive.lock(); a && *a) self->server_.answer(self, std::move(frames));
      });
    }
    if (bad) {
      totals.protocol_errors.fetch_add(1, std::memory_order_relaxed);
      self->fail();
      return;
    }
    if (!asked) self->read();
  });
}

void EchogramSession::on_answer(std::vector<std::shared_ptr<const std::string>> replies, unsigned streams, bool keep) {
  bool flooded = false, writing = false;
  {
    // One hold of the lock: a ping sent from another thread goes before the answer or after all
    // of it, with the streams of the same side (never the new streams ahead of their ack).
    const std::lock_guard lock(mutex_);
    if (closed_) return;
    streams_ = streams;
    // Replies are small and one per request (requests are bounded by the read loop): never dropped.
    for (auto& r : replies) queue_.push_kept(std::move(r));
    // Too many wrong tokens: the nack is queued; the session ends once it is written (write_next),
    // reading nothing more and sent no more pings.
    if (!keep) close_after_replies_ = true;
    // Requests faster than the answers drain close the session.
    flooded = queue_.size() > server_.limits().queue_frames * 2 + 64;
    writing = queue_.writing();
  }
  if (keep && flooded) {
    server_.totals_.protocol_errors.fetch_add(1, std::memory_order_relaxed);
    fail();
    return;
  }
  if (!writing) write_next();
  if (keep) read();
}

// --- One ping's frames, encoded once --------------------------------------------------------

PingFrames::PingFrames(std::shared_ptr<const core::Ping> ping, const core::Sounding& sounding, std::size_t ship_index,
                       double transducer_draft_m, double sound_speed_mps, bool input_stale)
    : ping_(std::move(ping)), sounding_(sounding), ship_index_(ship_index), draft_m_(transducer_draft_m),
      sound_speed_mps_(sound_speed_mps), stale_(input_stale) {}

void PingFrames::encode() {
  std::call_once(once_, [this] {
    m_ = encode_ping_messages(*ping_, sounding_, ship_index_, draft_m_, sound_speed_mps_, stale_);
    messages_ = {std::make_shared<const std::string>(m_.profile), std::make_shared<const std::string>(m_.profile6),
                 std::make_shared<const std::string>(m_.info)};
  });
}

std::shared_ptr<const std::string> PingFrames::for_streams(unsigned streams) {
  encode();
  const unsigned k = streams & 7u;
  std::lock_guard lock(mutex_);
  if (!by_streams_[k]) by_streams_[k] = std::make_shared<const std::string>(ping_frames_for(m_, k));
  return by_streams_[k];
}

const std::array<std::shared_ptr<const std::string>, 3>& PingFrames::messages() {
  encode();
  return messages_;
}

// --- Requests, the same on TCP and UDP -------------------------------------------------------

std::string ping_frames_for(const PingMessages& m, unsigned streams) {
  std::string out;
  if (streams & PingClient::stream_profile) out += m.profile;
  if (streams & PingClient::stream_profile6) out += m.profile6;
  if (streams & PingClient::stream_info) out += m.info;
  return out;
}

bool handle_ping_request(Hub& hub, ConnectionGate& gate, PingClient& client, const ping::Frame& f,
                         const std::function<void(std::string)>& send) {
  const auto src = ping::daemon_device_id;
  auto reply = [&](std::uint16_t id, const std::string& payload) { send(ping::encode_frame(id, payload, src, f.src_device_id)); };
  auto nack_of = [&](std::uint16_t id, const std::string& why) { reply(ping::id::nack, ping::encode(ping::Nack{id, why})); };
  auto nack = [&](const std::string& why) { nack_of(f.message_id, why); };
  auto ack = [&] { reply(ping::id::ack, ping::encode(ping::Ack{f.message_id})); };
  auto control = [&](const nlohmann::json& patch) {
    if (!client.authorised) {
      ++hub.out.control_refused;
      return nack("control needs the token: send ascii_text 'token=...' first");
    }
    const auto r = apply_settings(hub, patch);
    if (r.ok) ack();
    else nack(r.error);
  };
  auto u16 = [](double v) { return static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L)); };

  // A ping1d get, answered from the device state. One that cannot be answered is nacked under the
  // requested id, so a client waiting for that id or a nack (ping-python's request()) learns which.
  auto get = [&](std::uint16_t id) {
    const auto settings = settings_json(hub);
    const auto gain_index = ping::ping1d_gain_index(settings.at("gain").get<int>());
    const auto& last = hub.last_sounding;
    const bool depth = last.depth_below_transducer_m.has_value();
    const auto confidence = static_cast<std::uint16_t>(
        !depth ? 0 : last.detected ? std::clamp(std::lround(100.0 * last.confidence), 0L, 100L) : 100L);
    const std::uint32_t distance_mm = depth ? mm(*last.depth_below_transducer_m) : 0;
    const std::uint16_t pulse_us = hub.last_ping ? u16(hub.last_ping->settings.pulse_length_s * 1e6) : 0;
    const auto interval_ms = u16(settings.at("ping_interval_effective_ms").get<double>());
    const std::uint8_t auto_range = settings.at("auto_range").get<bool>() ? 1 : 0;
    // What a firmware_version or general_info reports: the simulator's version, not a Ping1D's.
    constexpr std::uint16_t fw_major = 0, fw_minor = 1;
    constexpr std::uint16_t rail_mv = 5000;  // no supply to measure: the 5 V rail's nominal value
    ping::Writer w;
    switch (id) {
      case ping::id::protocol_version: return reply(id, ping::encode(ping::ProtocolVersion{}));
      case ping::id::device_information: return reply(id, ping::encode(ping::DeviceInformation{}));
      case ping::id::firmware_version:  // device_type 1 echosounder, device_model 1 Ping1D
        return reply(id, w.u8(1).u8(1).u16(fw_major).u16(fw_minor).take());
      case ping::id::device_id: return reply(id, w.u8(src).take());
      case ping::id::voltage_5: return reply(id, w.u16(rail_mv).take());
      case ping::id::speed_of_sound:
        return reply(id, w.u32(static_cast<std::uint32_t>(std::lround(hub.scene.device.sound_speed_mps * 1000.0))).take());
      case ping::id::range:
        return reply(id, w.u32(mm(settings.at("shift_m").get<double>())).u32(mm(settings.at("range_m").get<double>())).take());
      case ping::id::mode_auto: return reply(id, w.u8(auto_range).take());
      case ping::id::ping_interval: return reply(id, w.u16(interval_ms).take());
      case ping::id::gain_setting: return reply(id, w.u32(gain_index).take());
      case ping::id::transmit_duration: return reply(id, w.u16(pulse_us).take());
      case ping::id::general_info:
        return reply(id, w.u16(fw_major).u16(fw_minor).u16(rail_mv).u16(interval_ms).u8(gain_index).u8(auto_range).take());
      case ping::id::distance_simple:
        return reply(id, w.u32(distance_mm).u8(static_cast<std::uint8_t>(confidence)).take());
      case ping::id::distance:
        return reply(id, w.u32(distance_mm).u16(confidence).u16(pulse_us).u32(static_cast<std::uint32_t>(hub.ping_number))
                             .u32(mm(settings.at("shift_m").get<double>())).u32(mm(settings.at("range_m").get<double>()))
                             .u32(gain_index).take());
      case ping::id::ping_enable: return reply(id, w.u8(settings.at("ping_enabled").get<bool>() ? 1 : 0).take());
      case ping::id::processor_temperature:
      case ping::id::pcb_temperature: return nack_of(id, "the simulator has no temperature sensor");
      case ping::id::profile:
      case ping::id::profile6_t:
      case ping::id::echotwin_ping_info: {
        if (!hub.last_ping) return nack_of(id, "no ping yet");
        auto m = encode_ping_messages(*hub.last_ping, last, hub.ship_index, hub.scene.transducer.draft_m,
                                      hub.scene.device.sound_speed_mps, hub.input_alarm.active);
        return send(id == ping::id::profile ? m.profile : id == ping::id::profile6_t ? m.profile6 : m.info);
      }
    }
    return nack_of(id, "request of message " + std::to_string(id) + " not supported");
  };

  switch (f.message_id) {
    case ping::id::general_request: {
      auto m = ping::decode_general_request(f.payload);
      if (!m) return nack("payload too short"), true;
      return get(m->requested_id), true;
    }
    case ping::id::continuous_start:
    case ping::id::continuous_stop: {
      ping::Reader r(f.payload);
      const auto id = r.u16();
      if (!id) return nack("payload too short"), true;
      const unsigned bit = *id == ping::id::profile              ? PingClient::stream_profile
                           : *id == ping::id::profile6_t         ? PingClient::stream_profile6
                           : *id == ping::id::echotwin_ping_info ? PingClient::stream_info
                                                                 : 0u;
      if (bit == 0) return nack("message " + std::to_string(*id) + " cannot be streamed (1300, 1308, 30100)"), true;
      if (f.message_id == ping::id::continuous_start) client.streams |= bit;
      else client.streams &= ~bit;
      return ack(), true;
    }
    case ping::id::set_range: {
      auto m = ping::decode_set_range(f.payload);
      if (!m) return nack("payload too short"), true;
      return control({{"range_m", pick_range_scale(hub, m->scan_length_mm / 1000.0)}, {"shift_m", m->scan_start_mm / 1000.0}}), true;
    }
    case ping::id::set_ping_interval: {
      auto m = ping::decode_set_ping_interval(f.payload);
      if (!m) return nack("payload too short"), true;
      return control({{"ping_interval_ms", m->ping_interval_ms}}), true;
    }
    case ping::id::set_gain_setting: {
      // Ping1D's index 0-6 (ping1d.json set_gain_setting), to our gain round(index * 9 / 6).
      auto m = ping::decode_set_gain_setting(f.payload);
      if (!m) return nack("payload too short"), true;
      if (m->gain_setting > ping::ping1d_gain_index_max) {
        ++hub.out.control_refused;  // a bad value, as apply_settings counts its own
        return nack("gain_setting " + std::to_string(m->gain_setting) + " outside 0..6"), true;
      }
      return control({{"gain", ping::gain_from_ping1d_index(m->gain_setting)}}), true;
    }
    case ping::id::set_mode_auto: {
      ping::Reader r(f.payload);
      const auto v = r.u8();
      if (!v) return nack("payload too short"), true;
      return control({{"auto_range", *v != 0}}), true;
    }
    case ping::id::set_ping_enable: {
      auto m = ping::decode_set_ping_enable(f.payload);
      if (!m) return nack("payload too short"), true;
      return control({{"ping_enabled", m->ping_enabled != 0}}), true;
    }
    case ping::id::ascii_text: {
      const std::string_view text = std::string_view(f.payload).substr(0, f.payload.find('\0'));
      if (text.substr(0, 6) != "token=") return nack("unknown text command"), true;
      // Back-off per address, shared with every port that takes the token, and a limit per client
      // (issue 18).
      auto& guard = gate.tokens;
      const auto outcome = guard.check(client.address, hub.control_token, text.substr(6), wall_clock_s());
      if (outcome == TokenGuard::Check::ok) {
        client.authorised = true;
        return ack(), true;
      }
      ++hub.out.control_refused;
      if (outcome == TokenGuard::Check::locked) {
        nack("too many wrong tokens from this address: try again in " +
             std::to_string(static_cast<int>(std::ceil(guard.locked_for_s(client.address, wall_clock_s())))) + " s");
      } else {
        nack("wrong token");
      }
      return ++client.wrong_tokens < max_wrong_tokens_per_connection;
    }
    default:
      ++hub.out.client_protocol_errors;
      return nack("message " + std::to_string(f.message_id) + " not supported"), true;
  }
}

// --- The Ping device on UDP -------------------------------------------------------------------

EchogramUdpServer::EchogramUdpServer(asio::io_context& io, const Endpoint& at, Hub& hub, EchogramLimits limits)
    : socket_(io), hub_(hub), limits_(limits) {
  const auto addr = resolve_address(at.address);
  open_control_ = is_open_control_address(addr.to_string());  // as the TCP port (DESIGN §6)
  const udp::endpoint ep(addr, at.port);
  socket_.open(ep.protocol());
  socket_.bind(ep);
  // The ping datagrams go out on a writer when there is one (server/fanout.hpp), from the same
  // port: a second descriptor of the socket (sendto from two threads is the kernel's to order).
  asio::io_context& out = limits_.fanout && limits_.fanout->size() > 0 ? limits_.fanout->context(0) : io;
  sender_ = std::make_shared<Sender>(out);
  const int fd = ::dup(socket_.native_handle());
  boost::system::error_code ec;
  if (fd >= 0) sender_->socket.assign(ep.protocol(), fd, ec);
  if (fd < 0 || ec) {
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("echogram udp://" + at.address + ":" + std::to_string(at.port) + ": cannot share the socket");
  }
}

void EchogramUdpServer::fold_totals() {
  const auto bytes = sender_->bytes.load(std::memory_order_relaxed);
  const auto frames = sender_->frames.load(std::memory_order_relaxed);
  hub_.out.echogram_bytes += bytes - folded_bytes_;
  hub_.out.echogram_frames += frames - folded_frames_;
  folded_bytes_ = bytes;
  folded_frames_ = frames;
}

void EchogramUdpServer::start() {
  hub_.publishers.add(lifetime_.of(this));
  receive();
}

void EchogramUdpServer::on_ping(const std::shared_ptr<const core::Ping>& p, const core::Sounding& s) {
  fold_totals();
  if (peers_.empty()) return;
  expire(clock_now_s(hub_));
  std::vector<std::pair<udp::endpoint, unsigned>> to;
  for (const auto& [ep, peer] : peers_)
    if (peer.client.streams != 0) to.emplace_back(ep, peer.client.streams);
  if (to.empty()) return;
  auto frames = std::make_shared<PingFrames>(p, s, hub_.ship_index, hub_.scene.transducer.draft_m,
                                             hub_.scene.device.sound_speed_mps, hub_.input_alarm.active);
  asio::dispatch(sender_->io, [sender = sender_, frames, to = std::move(to)] {
    if (!sender->socket.is_open()) return;
    const auto& m = frames->messages();
    for (const auto& [ep, k] : to) {
      // One datagram per message, as a Ping1D streams them.
      for (unsigned i = 0; i < 3; ++i) {
        if (!(k & (1u << i))) continue;
        const auto& d = m[i];
        sender->socket.async_send_to(asio::buffer(*d), ep, [sender, d](boost::system::error_code ec, std::size_t n) {
          if (ec) return;  // a lost datagram is UDP's, as with a device
          sender->bytes.fetch_add(n, std::memory_order_relaxed);
          sender->frames.fetch_add(1, std::memory_order_relaxed);
        });
      }
    }
  });
}

void EchogramUdpServer::stop() {
  lifetime_.end();
  *alive_ = false;
  alive_ = std::make_shared<bool>(false);
  boost::system::error_code ec;
  socket_.close(ec);
  asio::dispatch(sender_->io, [sender = sender_] {
    boost::system::error_code ignored;
    sender->socket.close(ignored);
  });
  fold_totals();
  for (const auto& [ep, peer] : peers_) count(peer.client.streams != 0, false);
  peers_.clear();
}

void EchogramUdpServer::count(bool was_streaming, bool is_streaming) {
  // A sender with a stream started is a client of the echogram as a TCP session is: in
  // echotwin_clients{kind="echogram"}, and a consumer of the engine's samples (server/demand.cpp).
  auto& out = hub_.out;
  if (!was_streaming && is_streaming) {
    ++out.echogram_clients;
    ++out.echogram_clients_total;
  } else if (was_streaming && !is_streaming && out.echogram_clients > 0) {
    --out.echogram_clients;
  }
}

void EchogramUdpServer::expire(double now_s) {
  std::erase_if(peers_, [&](const auto& kv) {
    if (now_s - kv.second.last_heard_s <= idle_s) return false;
    count(kv.second.client.streams != 0, false);
    return true;
  });
}

void EchogramUdpServer::receive() {
  socket_.async_receive_from(asio::buffer(buf_), from_, [this, alive = std::weak_ptr<bool>(alive_)](
                                                            boost::system::error_code ec, std::size_t n) {
    if (alive.expired() || ec == asio::error::operation_aborted) return;
    if (!ec) {
      const double now = clock_now_s(hub_);
      auto it = peers_.find(from_);
      if (it == peers_.end()) {
        // Forget senders that went silent before refusing a new one.
        expire(now);
        if (peers_.size() >= max_peers) {
          ++hub_.out.connections_refused;
          return receive();
        }
        it = peers_.emplace(from_, Peer{}).first;
        it->second.client.address = from_.address().to_string();
        it->second.client.authorised = open_control_;
      }
      auto& peer = it->second;
      peer.last_heard_s = now;
      const bool was_streaming = peer.client.streams != 0;
      // One datagram carries whole frames; a frame split over datagrams is not one.
      ping::FrameDecoder decoder(limits_.max_request_bytes);
      decoder.feed(std::string_view(buf_.data(), n));
      bool any = false, keep = true;
      const auto to = it->first;
      while (keep) {
        auto f = decoder.next();
        if (!f) break;
        any = true;
        keep = handle_ping_request(hub_, *limits_.gate, peer.client, *f, [&](std::string frame) {
          send(to, std::make_shared<const std::string>(std::move(frame)));
        });
      }
      if (!any || decoder.errors(ping::FrameError::bad_checksum) + decoder.errors(ping::FrameError::too_long) > 0 ||
          decoder.buffered() > 0)
        ++hub_.out.client_protocol_errors;
      if (!keep) {
        // Too many wrong tokens from this sender: forget it (its streams end); its address stays
        // locked out by the back-off.
        count(was_streaming, false);
        peers_.erase(it);
      } else {
        count(was_streaming, peer.client.streams != 0);
      }
    }
    receive();
  });
}

void EchogramUdpServer::send(const udp::endpoint& to, std::shared_ptr<const std::string> frame) {
  socket_.async_send_to(asio::buffer(*frame), to,
                        [this, frame, alive = std::weak_ptr<bool>(alive_)](boost::system::error_code ec, std::size_t n) {
                          if (alive.expired() || ec) return;  // a lost datagram is UDP's, as with a device
                          hub_.out.echogram_bytes += n;
                        });
}

}  // namespace echotwin::server
