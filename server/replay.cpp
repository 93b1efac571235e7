#include "server/replay.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <limits>
#include <thread>

#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"
#include "server/echogram.hpp"
#include "server/schedule.hpp"

namespace echotwin::server {

namespace {

constexpr double max_gap_s = 86400.0;

}  // namespace

std::string record_sender_address(std::string_view src) {
  // As server/net.cpp gives the ingest its sender: the IP, without port.
  if (src.substr(0, 6) == "udp://") src.remove_prefix(6);
  if (!src.empty() && src.front() == '[') {
    const auto close = src.find(']');
    return std::string(src.substr(1, close == std::string_view::npos ? std::string_view::npos : close - 1));
  }
  const auto colon = src.rfind(':');
  return std::string(colon == std::string_view::npos ? src : src.substr(0, colon));
}

core::Result<std::vector<protocol::RecordedDatagram>, std::string> load_recording(const std::string& path,
                                                                                 const core::InputsConfig& inputs) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::string("cannot open '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  auto parsed = protocol::parse_record_file(text.str());
  if (!parsed) return path + ":" + std::to_string(parsed.error().line) + ": " + parsed.error().reason;
  auto input = std::move(parsed).value();
  if (input.empty()) return path + ": no datagrams in the file";
  if (const auto err = assign_receive_times(input, inputs)) return path + ":" + *err;
  return input;
}

std::optional<std::string> assign_receive_times(std::vector<protocol::RecordedDatagram>& input,
                                                const core::InputsConfig& inputs) {
  // A scratch estimator reads the sentences as the daemon's would; its newest sample time is the
  // input clock of a file that has none of its own.
  core::OwnShipTracker clock(inputs);
  protocol::FrameOptions lenient;
  lenient.allow_missing_checksum = true;
  // The first full time in the file (TAG c:, ZDA, RMC date + time) is the day on which sentences
  // with a time of day only (GGA) are placed, read before or after it.
  double base_s = 0.0;
  for (const auto& d : input) {
    std::optional<double> full;
    if (d.receive_t_s) full = d.receive_t_s;
    protocol::for_each_sentence(d.bytes, lenient, [&](protocol::Result<protocol::TaggedSentence>&& r) {
      if (full || !r) return;
      const auto decoded = protocol::decode_sentence(r->sentence);
      if (!decoded) return;
      const auto st = protocol::observations_of(*decoded, r->tag ? &*r->tag : nullptr).time;
      if (st.epoch_s) full = st.epoch_s;
      else if (st.date_epoch_s && st.time_of_day_s) full = *st.date_epoch_s + *st.time_of_day_s;
    });
    if (full) {
      base_s = *full;
      break;
    }
  }
  std::optional<double> now;
  std::vector<std::size_t> waiting;  // untimed datagrams before the first time
  bool timed = false;                // a sentence with a time of its own has been read
  for (std::size_t i = 0; i < input.size(); ++i) {
    auto& d = input[i];
    if (!d.receive_t_s) {
      // All "received" at base_s: untimed sentences take the time of the last timed one (as
      // `echotwin nmea state` reads a file); only the newest sample time is used here.
      protocol::for_each_sentence(d.bytes, lenient, [&](protocol::Result<protocol::TaggedSentence>&& r) {
        if (!r) return;
        const auto decoded = protocol::decode_sentence(r->sentence);
        if (!decoded) return;
        const core::SourceInfo src{{}, r->tag ? r->tag->source : std::string_view{}, r->sentence.talker,
                                   protocol::decoded_kind(*decoded)};
        const auto obs = protocol::observations_of(*decoded, r->tag ? &*r->tag : nullptr);
        timed = timed || obs.time.epoch_s || obs.time.time_of_day_s;
        clock.observe(obs, src, base_s);
      });
      const auto t = clock.last_t_s();
      if (!t || !timed) {
        waiting.push_back(i);
        continue;
      }
      d.receive_t_s = now ? std::max(*now, *t) : *t;
    } else if (now && *d.receive_t_s < *now) {
      d.receive_t_s = *now;
    }
    if (now && *d.receive_t_s - *now > max_gap_s) {
      // A replay runs the ping schedule through every gap; one of more than a day is a broken
      // file (a wrong date), not a link outage.
      std::string why = std::to_string(d.line);
      why += ": the time jumps forward by " + std::to_string(static_cast<long long>(*d.receive_t_s - *now));
      why += " s (more than a day) from the datagram before";
      return why;
    }
    if (!now) {
      for (auto k : waiting) input[k].receive_t_s = *d.receive_t_s;
      waiting.clear();
    }
    now = d.receive_t_s;
  }
  if (waiting.empty()) return std::nullopt;
  // Appended, not "literal" + std::string: g++ 12 warns falsely (-Wrestrict) on the latter.
  std::string why = std::to_string(input[waiting.front()].line);
  why += ": no receive time (#@ t=) and no sentence with a time of its own (TAG c:, ZDA, RMC, GGA, ...) from here on";
  return why;
}

void setup_replay_hub(Hub& hub, const ReplayOptions& o, double start_s) {
  // As run_daemon sets up ship i (server/daemon.cpp).
  hub.started_t_s = start_s;
  hub.ship_id = o.ship_id;
  hub.ship_index = o.ship_index;
  hub.rng.seed(o.seed + o.ship_index);
  hub.ingest.set_source_filter(o.source_ids);
  hub.set_twin_config(o.twin);
  hub.world_seed = o.seed + o.ship_index;
  hub.ping_fn = engine_ping_fn(hub);
}

/// The recording's datagrams as a schedule: each due at its receive time (never before the clock).
class RecordingSchedule final : public Schedule {
 public:
  RecordingSchedule(std::vector<protocol::RecordedDatagram> input, std::vector<PlayerShip> ships)
      : input(std::move(input)), ships_(std::move(ships)) {}
  double due_s(double now_s) const override {
    return next < input.size() ? std::max(now_s, input[next].receive_t_s.value_or(now_s))
                               : std::numeric_limits<double>::infinity();
  }
  void run(double, double now_s) override { feed(next++, now_s); }
  void restart(double) override {}

  /// Datagram i to the ships of its input (or every ship), through their allow lists.
  void feed(std::size_t i, double now_s) {
    const auto& d = input[i];
    const std::string sender = record_sender_address(d.source);
    bool routed = false;
    if (!d.destination.empty())
      for (const auto& sh : ships_)
        routed = routed || std::find(sh.inputs.begin(), sh.inputs.end(), d.destination) != sh.inputs.end();
    for (const auto& sh : ships_) {
      if (routed && std::find(sh.inputs.begin(), sh.inputs.end(), d.destination) == sh.inputs.end()) continue;
      if (!sh.allow.empty() && std::find(sh.allow.begin(), sh.allow.end(), sender) == sh.allow.end())
        sh.hub->ingest.on_refused(d.bytes, protocol::ParseError::source_not_allowed, now_s, sender);
      else
        sh.hub->ingest.on_datagram(d.bytes, now_s, sender);
    }
    ++fed;
  }

  std::vector<protocol::RecordedDatagram> input;
  std::size_t next = 0;  ///< next datagram
  std::size_t fed = 0;

 private:
  std::vector<PlayerShip> ships_;
};

/// The player's virtual clock: the instant of the last event run.
class VirtualClock final : public Clock {
 public:
  double now_s() const override { return now; }
  double now = 0.0;
};

struct RecordPlayer::State {
  VirtualClock clock;
  Scheduler scheduler;
  RecordingSchedule* recording = nullptr;  ///< the scheduler's first schedule
  std::uint64_t batches = 0;
};

RecordPlayer::RecordPlayer(std::vector<protocol::RecordedDatagram> input, std::vector<PlayerShip> ships,
                           PlayerSinks sinks)
    : ships_(std::move(ships)), state_(std::make_unique<State>()) {
  if (!input.empty()) {
    start_ = input.front().receive_t_s.value_or(0.0);
    end_ = input.back().receive_t_s.value_or(start_);
  }
  ended_ = input.empty();
  State& st = *state_;
  st.clock.now = start_;
  // At one instant: datagrams, then pings, then output ticks (ships in order), then the logbook.
  st.recording = static_cast<RecordingSchedule*>(
      &st.scheduler.add(std::make_unique<RecordingSchedule>(std::move(input), ships_)));
  for (const auto& sh : ships_)
    // begin_ping keeps the schedule when transmission is off; it never leaves a job in flight
    // here, because ping_now finishes it on this thread.
    st.scheduler.add(std::make_unique<PingSchedule>(*sh.hub, [](Hub& hub, double t) { ping_now(hub, t); }));
  for (std::size_t k = 0; k < ships_.size(); ++k)
    st.scheduler.add(std::make_unique<OutputSchedule>(
        *ships_[k].hub, ships_[k].nmea, st.clock, [&st, k, sink = sinks.nmea](const NmeaBatch& batch, double now) {
          ++st.batches;
          if (sink) sink(k, now, batch);
        }));
  if (sinks.logbook) st.scheduler.add(std::make_unique<LogbookSchedule>(sinks.logbook));
  st.scheduler.restart(st.clock.now);
}

RecordPlayer::~RecordPlayer() = default;
RecordPlayer::RecordPlayer(RecordPlayer&&) noexcept = default;
RecordPlayer& RecordPlayer::operator=(RecordPlayer&&) noexcept = default;

double RecordPlayer::position_s() const { return state_->clock.now; }
std::size_t RecordPlayer::datagrams() const { return state_->recording->input.size(); }
std::size_t RecordPlayer::datagrams_fed() const { return state_->recording->next; }
std::size_t RecordPlayer::datagrams_fed_total() const { return state_->recording->fed; }
std::uint64_t RecordPlayer::nmea_batches() const { return state_->batches; }

double RecordPlayer::next_event_s() const {
  if (ended_) return std::numeric_limits<double>::infinity();
  const auto n = state_->scheduler.next(state_->clock.now);
  return n.t_s > end_ ? std::numeric_limits<double>::infinity() : n.t_s;
}

std::size_t RecordPlayer::run_until(double until_s, std::size_t max_events) {
  State& st = *state_;
  std::size_t ran = 0;
  while (!ended_ && ran < max_events) {
    const auto n = st.scheduler.next(st.clock.now);
    if (n.t_s > end_) {
      // The recording ends with its last datagram.
      ended_ = true;
      break;
    }
    if (n.t_s > until_s) break;
    st.clock.now = std::max(st.clock.now, n.t_s);
    ++ran;
    // On the virtual clock the event runs at the clock's instant: due and now are one.
    st.scheduler.run(n.index, st.clock.now, st.clock.now);
  }
  return ran;
}

void RecordPlayer::seek(double t_s, double preroll_s) {
  if (state_->recording->input.empty()) return;
  t_s = std::clamp(t_s, start_, end_);
  for (auto& sh : ships_) {
    Hub& h = *sh.hub;
    h.tracker = core::OwnShipTracker(h.scene.inputs);
    h.set_twin_config(h.twin.config());
    h.detector = core::BottomDetector{};
    h.last_sounding = core::Sounding{};
    h.last_ping.reset();
    h.last_ping_wall_s = -1e300;
    h.ping_in_gap = false;
    // Back in time, an alarm last sent after t_s would wait for the clock to pass that time again
    // before its next repeat: count the repeat interval from t_s at the latest.
    for (AlarmState* a : {&h.shallow_alarm, &h.input_alarm, &h.chart_alarm, &h.deep_alarm, &h.bottom_lost_alarm})
      a->last_sent_t_s = std::min(a->last_sent_t_s, t_s);
    // The pings before t_s are not the ones before the seek: no run of bottomless pings carries
    // over, and interference rejection has no previous ping to compare the next one with.
    h.pings_without_bottom = 0;
    h.picture.reset();
  }
  auto& rec = *state_->recording;
  auto& now = state_->clock.now;
  const auto& input = rec.input;
  const auto at_or_after = [&](double t) {
    return static_cast<std::size_t>(
        std::partition_point(input.begin(), input.end(),
                             [&](const protocol::RecordedDatagram& d) { return d.receive_t_s.value_or(start_) < t; }) -
        input.begin());
  };
  rec.next = at_or_after(t_s - preroll_s);
  const std::size_t stop = at_or_after(t_s);
  for (; rec.next < stop; ++rec.next) {
    now = input[rec.next].receive_t_s.value_or(start_);
    rec.feed(rec.next, now);
  }
  now = t_s;
  ended_ = false;
  state_->scheduler.restart(now);
}

namespace {

/// The replay's frames sink as a publisher of its ship, as the live daemon's echogram ports are:
/// each ping encoded as the echogram publisher encodes it (server/echogram.cpp), at the player's time.
class FramesPublisher final : public Publisher {
 public:
  FramesPublisher(const Hub& hub, const RecordPlayer& player, const std::function<void(double, const std::string&)>& sink)
      : hub_(hub), player_(player), sink_(sink) {}
  void on_ping(const std::shared_ptr<const core::Ping>& p, const core::Sounding& s) override {
    sink_(player_.position_s(), encode_ping_frames(*p, s, hub_.ship_index, hub_.scene.transducer.draft_m,
                                                   hub_.scene.device.sound_speed_mps, hub_.input_alarm.active));
  }

 private:
  const Hub& hub_;
  const RecordPlayer& player_;
  const std::function<void(double, const std::string&)>& sink_;
};

}  // namespace

ReplaySummary run_replay(const core::Scene& scene, const std::vector<protocol::RecordedDatagram>& input,
                         const ReplayOptions& options, const ReplaySinks& sinks) {
  ReplaySummary sum;
  if (input.empty()) return sum;
  Hub hub(scene);
  const double start = input.front().receive_t_s.value_or(0.0);
  setup_replay_hub(hub, options, start);

  PlayerShip ship;
  ship.hub = &hub;
  ship.nmea = options.nmea;
  PlayerSinks ps;
  if (sinks.nmea) ps.nmea = [&](std::size_t, double now, const NmeaBatch& b) { sinks.nmea(now, b.joined()); };
  RecordPlayer player(input, {ship}, ps);
  sum.start_s = player.start_s();
  sum.end_s = player.end_s();
  std::shared_ptr<Publisher> frames;  // registered weakly: lives as long as the run
  if (sinks.frames) {
    // The frames are the replay's echogram consumer for the whole run (server/demand.hpp).
    ++hub.demand.fixed_consumers;
    frames = std::make_shared<FramesPublisher>(hub, player, sinks.frames);
    hub.publishers.add(frames);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  for (;;) {
    const double t = player.next_event_s();
    if (!std::isfinite(t)) break;
    if (options.speed > 0.0)
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>((t - sum.start_s) / options.speed)));
    player.run_until(t);
  }
  sum.datagrams = player.datagrams_fed();
  sum.pings = hub.out.pings;
  sum.nmea_batches = player.nmea_batches();
  sum.ingest = hub.ingest.counters();
  return sum;
}

}  // namespace echotwin::server
