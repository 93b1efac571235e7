#include "server/ws_console.hpp"

#include <cmath>
#include <mutex>

#include <spdlog/spdlog.h>

#include "server/fanout.hpp"
#include "server/net.hpp"

namespace echotwin::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;

ConsoleFeed::ConsoleFeed(asio::io_context& io, Hub& hub, ControlPolicy policy, FanoutPool* fanout)
    : io_(io), timer_(io), hub_(hub), policy_(std::move(policy)), fanout_(fanout) {}

const ConsoleCounters& ConsoleFeed::counters() const {
  // Relaxed: counts on their own, read on the io thread.
  counters_.frames_sent = totals_.frames_sent.load(std::memory_order_relaxed);
  counters_.frames_dropped = totals_.frames_dropped.load(std::memory_order_relaxed);
  counters_.bytes_sent = totals_.bytes_sent.load(std::memory_order_relaxed);
  counters_.max_queue_depth = totals_.max_queue_depth.load(std::memory_order_relaxed);
  return counters_;
}

ConsoleCounters& ConsoleFeed::counters() {
  std::as_const(*this).counters();
  return counters_;
}

void ConsoleFeed::start() {
  hub_.publishers.add(weak_from_this());
  tick();
}

void ConsoleFeed::on_settings(const nlohmann::json&) { broadcast_text({{"type", "settings"}, {"settings", settings()}}); }

void ConsoleFeed::on_playback() {
  if (!hub_.playback) return;
  broadcast_text({{"type", "playback"}, {"playback", hub_.playback->status()}});
  if (sessions_.empty()) return;
  send_all(state_message(), false);
}

void ConsoleFeed::stop() {
  stopped_ = true;
  timer_.cancel();
  auto sessions = sessions_;
  for (const auto& s : sessions) s->close();
  hub_.demand.console_clients -= std::min<std::uint64_t>(hub_.demand.console_clients, sessions_.size());
  sessions_.clear();
}

void ConsoleFeed::accept(beast::tcp_stream stream, http::request<http::string_body> req, ConsoleAccess access,
                         std::shared_ptr<void> slot) {
  if (!fanout_ || fanout_->size() == 0) {
    std::make_shared<ConsoleSession>(std::move(stream), shared_from_this(), std::move(access), std::move(slot))
        ->start(std::move(req));
    return;
  }
  // The upgraded connection moves to the next writer; the handshake's answer is written there.
  auto& to = fanout_->context(next_writer_++ % fanout_->size());
  hand_over(stream.release_socket(), to,
            [feed = shared_from_this(), req = std::move(req), access = std::move(access), slot = std::move(slot)](
                tcp::socket* moved) mutable {
              if (!moved) {
                // The slot is the io thread's gate's: given back there.
                asio::post(feed->io(), [slot = std::move(slot)]() mutable { slot.reset(); });
                return;
              }
              std::make_shared<ConsoleSession>(beast::tcp_stream(std::move(*moved)), std::move(feed), std::move(access),
                                               std::move(slot))
                  ->start(std::move(req));
            });
}

nlohmann::json ConsoleFeed::settings() const {
  nlohmann::json j = settings_json(hub_);
  if (!j.is_object()) j = nlohmann::json::object();
  j["palette"] = display_.palette;
  j["brightness"] = display_.brightness;
  j["depth_reference"] = display_.depth_reference;
  return j;
}

ControlOutcome ConsoleFeed::apply(nlohmann::json patch) {
  const DisplaySettings before = display_;
  DisplaySettings next = display_;
  if (auto err = take_display_keys(patch, next)) return {false, *err};
  display_ = next;  // before apply_settings, so the settings its listeners send already show it
  if (!patch.empty()) {
    auto outcome = apply_settings(hub_, patch);
    if (!outcome.ok) {
      display_ = before;
      return outcome;
    }
  } else if (display_ != before) {
    broadcast_text({{"type", "settings"}, {"settings", settings()}});
  }
  return {true, {}};
}

void ConsoleFeed::add(const std::shared_ptr<ConsoleSession>& s) {
  if (stopped_) {
    s->close();
    return;
  }
  sessions_.insert(s);
  ++counters_.clients_total;
  counters_.clients = sessions_.size();
  ++hub_.demand.console_clients;  // an echogram consumer of the ship (server/demand.hpp)
}

void ConsoleFeed::remove(const std::shared_ptr<ConsoleSession>& s, bool dropped) {
  const bool was = sessions_.erase(s) > 0;
  if (was && dropped) ++counters_.clients_dropped;
  if (was) --hub_.demand.console_clients;
  counters_.clients = sessions_.size();
}

void ConsoleFeed::greet(ConsoleSession& s) {
  nlohmann::json hello{{"type", "hello"},
                       {"protocol", console_ping_version},
                       {"control", s.control()},
                       {"access", access_name(s.policy())},
                       {"logbook", hub_.logbook != nullptr},
                       {"ship", {{"id", hub_.ship_id}, {"index", hub_.ship_index}}},
                       {"ships", hub_.fleet ? hub_.fleet->size() : std::size_t{1}},
                       {"scene", scene_summary_json(hub_.scene, hub_.scene_label)},
                       {"playback", hub_.playback ? hub_.playback->status() : nlohmann::json(nullptr)}};
  s.send(std::make_shared<const std::string>(hello.dump()), false);
  s.send(std::make_shared<const std::string>(nlohmann::json{{"type", "settings"}, {"settings", settings()}}.dump()), false);
  s.send(state_message(), false);
}

namespace {
/// One ping's console frame, encoded once by the first console's thread that sends it.
struct LazyConsoleFrame {
  std::shared_ptr<const core::Ping> ping;
  core::Sounding sounding;
  std::once_flag once;
  std::string frame;
  const std::string& get() {
    std::call_once(once, [this] { frame = encode_console_ping(*ping, sounding); });
    return frame;
  }
};
}  // namespace

void ConsoleFeed::on_ping(const std::shared_ptr<const core::Ping>& ping, const core::Sounding& sounding) {
  if (sessions_.empty() || !ping) return;
  auto lazy = std::make_shared<LazyConsoleFrame>();
  lazy->ping = ping;
  lazy->sounding = sounding;
  const auto all = sessions_;  // a queue may drop its session
  for (const auto& s : all)
    asio::dispatch(s->executor(), [s, lazy] { s->queue(std::shared_ptr<const std::string>(lazy, &lazy->get()), true); });
}

void ConsoleFeed::broadcast_text(const nlohmann::json& message) {
  if (sessions_.empty()) return;
  send_all(std::make_shared<const std::string>(message.dump()), false);
}

void ConsoleFeed::send_all(const std::shared_ptr<const std::string>& buf, bool binary) {
  // Over a copy: a send may drop its session (queue full, write stalled), which erases it from
  // sessions_ and would leave the loop's iterator dangling.
  const auto all = sessions_;
  for (const auto& s : all) s->send(buf, binary);
}

ControlOutcome ConsoleFeed::playback(const nlohmann::json& request) {
  if (!hub_.playback) return {false, "the daemon runs live: no recording is playing (echotwind --play FILE)"};
  auto outcome = hub_.playback->control(request);
  if (!outcome.ok) {
    ++hub_.out.control_refused;
    return outcome;
  }
  publish_playback(hub_);  // the consoles of every ship show it at once
  ++hub_.out.control_requests;
  return outcome;
}

std::shared_ptr<const std::string> ConsoleFeed::state_message() const {
  const double now = clock_now_s(hub_);
  // The alarms ride along: they change with the depth, not with a settings change, and every
  // console must show them (and their acknowledgement) within a second.
  const auto alarms = settings_json(hub_).value("alarms", nlohmann::json::object());
  return std::make_shared<const std::string>(R"({"type":"state","state":)" + render_state_json(hub_, now) +
                                             R"(,"alarms":)" + alarms.dump() + R"(,"consoles":)" +
                                             std::to_string(sessions_.size()) + "}");
}

void ConsoleFeed::tick() {
  if (stopped_) return;
  if (!sessions_.empty()) {
    send_all(state_message(), false);
  }
  timer_.expires_after(std::chrono::seconds(1));
  timer_.async_wait([weak = std::weak_ptr<ConsoleFeed>(shared_from_this())](boost::system::error_code ec) {
    if (ec) return;
    if (auto self = weak.lock()) self->tick();
  });
}

// --- one console ---------------------------------------------------------------------------------

ConsoleSession::ConsoleSession(beast::tcp_stream stream, std::shared_ptr<ConsoleFeed> feed, ConsoleAccess access,
                               std::shared_ptr<void> slot)
    : ws_(std::move(stream)), feed_(std::move(feed)), access_(std::move(access)), slot_(std::move(slot)) {}

void ConsoleSession::start(http::request<http::string_body> req) {
  beast::get_lowest_layer(ws_).expires_never();
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  // Pings from our side find a console that vanished without closing (a tablet going to sleep).
  timeouts.idle_timeout = std::chrono::seconds(60);
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& res) { res.set(http::field::server, "echotwind"); }));
  ws_.read_message_max(max_message_bytes);
  ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
    if (ec) {
      spdlog::debug("ws accept: {}", ec.message());
      self->close_here();
      return;
    }
    self->open_ = true;
    // The feed is the io thread's: it counts the console and greets it there; reading starts
    // once the greeting is queued.
    asio::post(self->feed_->io(), [self] {
      self->feed_->add(self);
      self->feed_->greet(*self);
      asio::dispatch(self->executor(), [self] {
        if (!self->closed_) self->read();
      });
    });
  });
}

void ConsoleSession::read() {
  ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
    if (ec) {
      // Closed by the peer, a frame over max_message_bytes, a protocol error or the idle timeout.
      if (ec != websocket::error::closed && ec != asio::error::operation_aborted)
        spdlog::debug("ws read: {}", ec.message());
      if (ec == websocket::error::message_too_big) {
        asio::post(self->feed_->io(), [feed = self->feed_] {
          ++feed->counters().messages_rejected;
          ++feed->hub().out.client_protocol_errors;
        });
      }
      self->close_here();
      return;
    }
    const bool text = self->ws_.got_text();
    auto data = beast::buffers_to_string(self->in_.data());
    self->in_.consume(self->in_.size());
    // Answered on the io thread (it acts on the Hub); the next read waits for that, so the
    // messages stay in order and nothing is read after a cut-off.
    asio::post(self->feed_->io(), [self, text, data = std::move(data)] {
      ++self->feed_->counters().messages_in;
      if (!text) {
        ++self->feed_->counters().messages_rejected;
        self->reply({{"type", "error"}, {"error", "binary messages are not accepted"}});
      } else {
        self->on_message(data);
      }
      asio::dispatch(self->executor(), [self] {
        if (!self->closed_ && !self->closing_) self->read();
      });
    });
  });
}
void ConsoleSession::on_message(std::string_view text) {
  auto& counters = feed_->counters();
  const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("type") || !j["type"].is_string()) {
    ++counters.messages_rejected;
    ++feed_->hub().out.client_protocol_errors;
    reply({{"type", "error"}, {"error", "a message is a JSON object with a string \"type\""}});
    return;
  }
  const std::string type = j["type"];
  nlohmann::json id = j.contains("id") ? j["id"] : nlohmann::json(nullptr);
  if (type == "auth") {
    const bool given = j.contains("token") && j["token"].is_string();
    bool ok = access_.control;
    std::string error;
    if (!ok && !given) {
      error = "\"token\" must be a string";
    } else if (!ok && access_.policy.token.empty()) {
      error = "this server is view-only: no control_token is configured";
    } else if (!ok) {
      // Back-off per address, shared with every port that takes the token (issue 18 item 3).
      const auto outcome = access_.tokens->check(access_.address, access_.policy.token, j["token"].get<std::string>(),
                                                 wall_clock_s());
      ok = outcome == TokenGuard::Check::ok;
      if (outcome == TokenGuard::Check::locked)
        error = "too many wrong tokens from this address: try again in " +
                std::to_string(static_cast<int>(std::ceil(access_.tokens->locked_for_s(access_.address, wall_clock_s())))) + " s";
      else if (!ok)
        error = "wrong token";
    }
    if (ok) access_.control = true;
    else ++counters.messages_rejected;
    nlohmann::json r{{"type", "access"}, {"id", id}, {"control", access_.control}, {"ok", ok}};
    if (!ok) r["error"] = error;
    reply(r);
    if (!ok && given && ++wrong_tokens_ >= max_wrong_tokens_per_connection) {
      // A guesser gets a few tries per connection, then reconnects into the address back-off.
      // The reply goes out first (write_next closes once the queue is empty); nothing more is read.
      asio::dispatch(executor(), [self = shared_from_this()] { self->close_after_replies(); });
    }
    return;
  }
  if (type == "set" || type == "ack_alarm") {
    if (!access_.control) {
      ++counters.messages_rejected;
      ++feed_->hub().out.control_refused;
      reply({{"type", "result"}, {"id", id}, {"ok", false}, {"error", "no control rights on this console (token needed)"}});
      return;
    }
    nlohmann::json patch = type == "ack_alarm" ? nlohmann::json{{"acknowledge_alarms", true}}
                                               : (j.contains("settings") ? j["settings"] : nlohmann::json());
    if (!patch.is_object()) {
      ++counters.messages_rejected;
      reply({{"type", "result"}, {"id", id}, {"ok", false}, {"error", "\"settings\" must be a JSON object"}});
      return;
    }
    const auto outcome = feed_->apply(std::move(patch));
    if (!outcome.ok) ++counters.messages_rejected;
    nlohmann::json r{{"type", "result"}, {"id", id}, {"ok", outcome.ok}};
    if (!outcome.ok) r["error"] = outcome.error;
    reply(r);
    return;
  }
  if (type == "playback") {
    // Pause, speed and seek of a recording the daemon plays (echotwind --play).
    if (!access_.control) {
      ++counters.messages_rejected;
      ++feed_->hub().out.control_refused;
      reply({{"type", "result"}, {"id", id}, {"ok", false}, {"error", "no control rights on this console (token needed)"}});
      return;
    }
    const auto outcome = feed_->playback(j.contains("playback") ? j["playback"] : nlohmann::json());
    if (!outcome.ok) ++counters.messages_rejected;
    nlohmann::json r{{"type", "result"}, {"id", id}, {"ok", outcome.ok}};
    if (!outcome.ok) r["error"] = outcome.error;
    reply(r);
    return;
  }
  if (type == "ping") {
    reply({{"type", "pong"}, {"id", id}});
    return;
  }
  ++counters.messages_rejected;
  reply({{"type", "error"}, {"id", id}, {"error", "unknown message type '" + type + "'"}});
}

void ConsoleSession::reply(const nlohmann::json& j) { send(std::make_shared<const std::string>(j.dump()), false); }

void ConsoleSession::send(std::shared_ptr<const std::string> data, bool binary) {
  asio::dispatch(executor(), [self = shared_from_this(), data = std::move(data), binary]() mutable {
    self->queue(std::move(data), binary);
  });
}

void ConsoleSession::close() {
  asio::dispatch(executor(), [self = shared_from_this()] { self->close_here(); });
}

void ConsoleSession::close_after_replies() {
  if (closed_) return;
  closing_ = true;
  if (!writing_) write_next();
}

void ConsoleSession::queue(std::shared_ptr<const std::string> data, bool binary) {
  if (closed_ || !open_ || (closing_ && binary)) return;
  auto& totals = feed_->totals();
  const double now = wall_clock_s();
  auto drop = [&] {
    asio::post(feed_->io(), [feed = feed_, self = shared_from_this()] { feed->remove(self, true); });
    close_here();
  };
  if (writing_ && now - write_started_s_ > max_write_stall_s) {
    spdlog::info("console dropped: no write completed in {} s", max_write_stall_s);
    return drop();
  }
  if (binary && queued_frames_ >= max_queued_frames) {
    // The oldest queued ping frame goes; the one being written (the front) must stay whole.
    for (auto it = queue_.begin() + (writing_ ? 1 : 0); it != queue_.end(); ++it) {
      if (it->binary) {
        queue_.erase(it);
        --queued_frames_;
        totals.frames_dropped.fetch_add(1, std::memory_order_relaxed);
        break;
      }
    }
  }
  if (!binary && queue_.size() - queued_frames_ >= max_queued_text) {
    spdlog::info("console dropped: {} messages queued", queue_.size());
    return drop();
  }
  queue_.push_back({std::move(data), binary});
  if (binary) ++queued_frames_;
  // The deepest queue of any console of the feed, whichever thread it is on.
  const std::uint64_t depth = queue_.size();
  auto seen = totals.max_queue_depth.load(std::memory_order_relaxed);
  while (depth > seen && !totals.max_queue_depth.compare_exchange_weak(seen, depth, std::memory_order_relaxed)) {
  }
  if (!writing_) write_next();
}

void ConsoleSession::write_next() {
  if (queue_.empty() || closed_) {
    writing_ = false;
    if (closing_ && !closed_) {
      writing_ = true;  // the close frame is the last write
      ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, "too many wrong tokens"),
                      [self = shared_from_this()](beast::error_code) { self->close_here(); });
    }
    return;
  }
  writing_ = true;
  write_started_s_ = wall_clock_s();
  const auto& front = queue_.front();
  ws_.binary(front.binary);
  ws_.async_write(asio::buffer(*front.data), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
    if (ec) {
      self->close_here();
      return;
    }
    auto& totals = self->feed_->totals();
    totals.bytes_sent.fetch_add(n, std::memory_order_relaxed);
    if (self->queue_.front().binary) {
      totals.frames_sent.fetch_add(1, std::memory_order_relaxed);
      --self->queued_frames_;
    }
    self->queue_.pop_front();
    self->write_next();
  });
}

void ConsoleSession::close_here() {
  if (closed_) return;
  closed_ = true;
  // The queue stays: a write in flight still reads its front buffer until its handler runs. The
  // feed and the connection slot are the io thread's.
  asio::post(feed_->io(), [feed = feed_, self = shared_from_this(), slot = std::move(slot_)]() mutable {
    feed->remove(self, false);
    slot.reset();
  });
  beast::error_code ec;
  auto& sock = beast::get_lowest_layer(ws_).socket();
  sock.shutdown(tcp::socket::shutdown_both, ec);
  sock.close(ec);
}

}  // namespace echotwin::server
