#include "server/replay.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"
#include "server/echogram.hpp"

namespace echotwin::server {

namespace {

constexpr double max_gap_s = 86400.0;

/// The sender address the daemon's ingest sees (server/net.cpp: the IP, without port) from a
/// record's "udp://IP:PORT" or "udp://[IPv6]:PORT".
std::string sender_address(std::string_view src) {
  if (src.substr(0, 6) == "udp://") src.remove_prefix(6);
  if (!src.empty() && src.front() == '[') {
    const auto close = src.find(']');
    return std::string(src.substr(1, close == std::string_view::npos ? std::string_view::npos : close - 1));
  }
  const auto colon = src.rfind(':');
  return std::string(colon == std::string_view::npos ? src : src.substr(0, colon));
}

}  // namespace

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

ReplaySummary run_replay(const core::Scene& scene, const std::vector<protocol::RecordedDatagram>& input,
                         const ReplayOptions& options, const ReplaySinks& sinks) {
  ReplaySummary sum;
  if (input.empty()) return sum;
  const double start = input.front().receive_t_s.value_or(0.0);
  const double end = input.back().receive_t_s.value_or(start);
  sum.start_s = start;
  sum.end_s = end;

  Hub hub(scene);
  setup_replay_hub(hub, options, start);
  double now = start;
  if (sinks.frames) {
    // As the echogram publisher encodes each ping (server/echogram.cpp).
    hub.ping_listeners.push_back([&](const std::shared_ptr<const core::Ping>& p, const core::Sounding& s) {
      sinks.frames(now, encode_ping_frames(*p, s, hub.ship_index, hub.scene.transducer.draft_m,
                                           hub.scene.device.sound_speed_mps, hub.input_alarm.active));
    });
  }
  const double period = options.nmea.interval_s > 0 ? options.nmea.interval_s : hub.scene.device.output_interval_s;
  // The daemon's output timer fires on whole multiples of the period; counted, not re-derived from
  // now, so that a tick exactly on a multiple cannot be taken twice.
  long long tick = static_cast<long long>(std::floor(start / period)) + 1;

  const auto wall0 = std::chrono::steady_clock::now();
  const auto pace = [&](double t) {
    if (options.speed <= 0.0) return;
    std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>((t - start) / options.speed)));
  };

  constexpr double never = std::numeric_limits<double>::infinity();
  std::size_t i = 0;
  for (;;) {
    const double t_rec = i < input.size() ? input[i].receive_t_s.value_or(now) : never;
    const double t_ping = std::max(start, hub.last_ping_wall_s + ping_interval_s(hub));
    const double t_out = static_cast<double>(tick) * period;
    const double t = std::min({t_rec, t_ping, t_out});
    if (t > end) break;
    now = std::max(now, t);
    pace(now);
    if (t_rec <= t) {
      const auto& d = input[i++];
      hub.ingest.on_datagram(d.bytes, now, sender_address(d.source));
      ++sum.datagrams;
    } else if (t_ping <= t) {
      // begin_ping keeps the schedule when transmission is off; it never leaves a job in flight
      // here, because ping_now finishes it on this thread.
      ping_now(hub, now);
    } else {
      ++tick;
      const auto batch = nmea_output(hub, options.nmea, now);
      if (batch.sentences.empty()) continue;
      ++sum.nmea_batches;
      if (sinks.nmea) sinks.nmea(now, batch.joined());
    }
  }
  sum.pings = hub.out.pings;
  sum.ingest = hub.ingest.counters();
  return sum;
}

}  // namespace echotwin::server
