// echotwin bus tap|state|command: the DDS bus from a second process (docs/protocol.md "DDS bus").
//   tap      prints what is on the bus as JSON lines, one per sample
//   state    publishes own-ship state (fixed, or sailing straight at --sog-kn), as a bridge simulator would
//   command  sends an instructor command and prints the daemons' results
// Built only with Cyclone DDS (ECHOTWIN_WITH_DDS); otherwise `echotwin bus` says so and fails.

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "clients/cli/command.hpp"
#include "server/bus/auth.hpp"

#ifdef ECHOTWIN_WITH_DDS
#include <nlohmann/json.hpp>

#include "core/geo/local_frame.hpp"
#include "server/bus/dds.hpp"
#endif

namespace echotwin::cli {

namespace {

#ifdef ECHOTWIN_WITH_DDS

namespace b = echotwin::bus;

std::atomic<bool> stop_requested{false};

void catch_signals() {
  std::signal(SIGINT, [](int) { stop_requested = true; });
  std::signal(SIGTERM, [](int) { stop_requested = true; });
}

double wall_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct CommonArgs {
  unsigned domain = 0;
  std::string partition = "echotwin";
  b::BusConfig config() const { return {domain, partition}; }
};

void add_common(CLI::App* sub, CommonArgs& c) {
  sub->add_option("--domain", c.domain, "DDS domain")->check(CLI::Range(0, 232))->capture_default_str();
  sub->add_option("--partition", c.partition, "DDS partition (the exercise)")->capture_default_str();
}

/// Waits until a writer has matched at least `n` readers (so that a best-effort first sample is
/// not sent into the void), or the timeout passes. Returns the matched count.
std::uint32_t wait_matched(dds_entity_t writer, std::uint32_t n, double timeout_s) {
  const double end = wall_s() + timeout_s;
  dds_publication_matched_status_t st{};
  while (!stop_requested) {
    dds_get_publication_matched_status(writer, &st);
    if (st.current_count >= n || wall_s() >= end) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return st.current_count;
}

// --- tap -------------------------------------------------------------------------------------

struct TapArgs {
  CommonArgs common;
  std::vector<std::string> topics;
  std::string ship;
  double duration_s = 0.0;
  long count = 0;
  bool samples = false;
};

int run_tap(const TapArgs& a) {
  std::set<std::string> wanted(a.topics.begin(), a.topics.end());
  for (const auto& t : wanted) {
    bool known = false;
    for (int i = 0; i < b::topic_count; ++i) known = known || t == b::topic_short_name(static_cast<b::Topic>(i));
    if (!known) {
      std::cerr << "echotwin bus tap: unknown topic '" << t
                << "' (own_ship_state, sounding, echogram_line, device_settings, alarm, instructor_command, "
                   "command_result)\n";
      return 2;
    }
  }
  catch_signals();
  b::Participant p(a.common.config());
  const dds_entity_t ws = dds_create_waitset(p.handle());
  struct Tap {
    b::Topic topic;
    dds_entity_t reader;
  };
  std::vector<Tap> taps;
  for (int i = 0; i < b::topic_count; ++i) {
    const auto t = static_cast<b::Topic>(i);
    if (!wanted.empty() && !wanted.count(b::topic_short_name(t))) continue;
    const dds_entity_t r = p.reader(t);
    dds_waitset_attach(ws, dds_create_readcondition(r, DDS_ANY_STATE), r);
    taps.push_back({t, r});
  }
  long printed = 0;
  const double start = wall_s();
  auto emit = [&](b::Topic t, nlohmann::json j, const dds_sample_info_t& info) {
    if (!a.ship.empty() && j.value("ship_id", std::string()) != a.ship) return;
    if (a.count > 0 && printed >= a.count) return;
    nlohmann::json line{{"topic", b::topic_short_name(t)}};
    line.update(j);
    line["rx_t_s"] = wall_s();
    line["source_timestamp_s"] = static_cast<double>(info.source_timestamp) * 1e-9;
    std::cout << line.dump() << '\n' << std::flush;
    ++printed;
  };
  while (!stop_requested && (a.count <= 0 || printed < a.count)) {
    double left = 0.2;
    if (a.duration_s > 0) {
      left = std::min(left, a.duration_s - (wall_s() - start));
      if (left <= 0) break;
    }
    dds_waitset_wait(ws, nullptr, 0, DDS_SECS(1) * left);
    for (const auto& tap : taps) {
      auto each = [&](auto tag) {
        using T = decltype(tag);
        b::take_each<T>(tap.reader, [&](const T& s, const dds_sample_info_t& info) {
          if constexpr (std::is_same_v<T, echotwin_bus_EchogramLine>)
            emit(tap.topic, b::to_json(s, a.samples), info);
          else
            emit(tap.topic, b::to_json(s), info);
        });
      };
      switch (tap.topic) {
        case b::Topic::own_ship_state: each(echotwin_bus_OwnShipState{}); break;
        case b::Topic::sounding: each(echotwin_bus_Sounding{}); break;
        case b::Topic::echogram_line: each(echotwin_bus_EchogramLine{}); break;
        case b::Topic::device_settings: each(echotwin_bus_DeviceSettings{}); break;
        case b::Topic::alarm: each(echotwin_bus_Alarm{}); break;
        case b::Topic::instructor_command: each(echotwin_bus_InstructorCommand{}); break;
        case b::Topic::command_result: each(echotwin_bus_CommandResult{}); break;
      }
    }
  }
  return 0;
}

// --- state -----------------------------------------------------------------------------------

struct StateArgs {
  CommonArgs common;
  b::OwnShipValue v;
  double rate_hz = 1.0;
  double duration_s = 0.0;
  long count = 0;
  double wait_match_s = 5.0;
  bool print = false;
  std::string token;  ///< the daemons' control token, to sign each state with; "" unsigned
};

int run_state(StateArgs a) {
  if (!std::isfinite(a.v.lat_deg) || !std::isfinite(a.v.lon_deg)) {
    std::cerr << "echotwin bus state: --lat and --lon are needed\n";
    return 2;
  }
  // Signed with the daemons' control token (server/bus/auth.hpp); --token, else the environment's.
  if (a.token.empty())
    if (const char* env = std::getenv("ECHOTWIN_CONTROL_TOKEN")) a.token = env;
  catch_signals();
  b::Participant p(a.common.config());
  const dds_entity_t w = p.writer(b::Topic::own_ship_state);
  const auto matched = wait_matched(w, 1, a.wait_match_s);
  if (matched == 0) std::cerr << "echotwin bus state: no reader matched yet; publishing anyway\n";
  // Sailing: straight along the course (COG, else heading) at SOG, on the WGS 84 geodesic.
  const bool sailing = std::isfinite(a.v.sog_kn) && a.v.sog_kn > 0;
  const double course_deg = std::isfinite(a.v.cog_deg) ? a.v.cog_deg : (std::isfinite(a.v.heading_deg) ? a.v.heading_deg : 0.0);
  const core::GeoPoint start{a.v.lat_deg, a.v.lon_deg};
  using clock = std::chrono::system_clock;
  const auto t0 = clock::now();
  const auto period = std::chrono::duration<double>(1.0 / a.rate_hz);
  for (long n = 0; !stop_requested && (a.count <= 0 || n < a.count); ++n) {
    const auto due = t0 + std::chrono::duration_cast<clock::duration>(period * static_cast<double>(n));
    std::this_thread::sleep_until(due);
    const double elapsed_s = std::chrono::duration<double>(due - t0).count();
    if (a.duration_s > 0 && elapsed_s > a.duration_s) break;
    b::OwnShipValue v = a.v;
    v.t_s = std::chrono::duration<double>(due.time_since_epoch()).count();
    if (sailing) {
      const auto pt = core::geodesic_direct(start, course_deg, a.v.sog_kn * 1852.0 / 3600.0 * elapsed_s).point;
      v.lat_deg = pt.lat_deg;
      v.lon_deg = pt.lon_deg;
      if (!std::isfinite(v.cog_deg)) v.cog_deg = course_deg;
    }
    const dds_return_t rc = b::write_own_ship(w, v, a.token);
    if (rc < 0) {
      std::cerr << "echotwin bus state: dds_write: " << dds_strretcode(rc) << "\n";
      return 1;
    }
    if (a.print) {
      echotwin_bus_OwnShipState s{};
      s.ship_id = b::cstr(v.ship_id);
      s.source_id = b::cstr(v.source_id);
      s.t_s = v.t_s, s.lat_deg = v.lat_deg, s.lon_deg = v.lon_deg, s.heading_deg = v.heading_deg, s.sog_kn = v.sog_kn;
      s.cog_deg = v.cog_deg, s.rot_deg_per_min = v.rot_deg_per_min, s.stw_kn = v.stw_kn, s.roll_deg = v.roll_deg;
      s.pitch_deg = v.pitch_deg, s.heave_m = v.heave_m;
      const std::string auth = a.token.empty() ? std::string() : b::sign_state(a.token, v.ship_id, v.source_id, b::state_fields(s));
      s.auth = b::cstr(auth);
      std::cout << b::to_json(s).dump() << '\n' << std::flush;
    }
  }
  // Best-effort samples still in flight when the participant goes would be lost to a slow reader.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return 0;
}

// --- command ---------------------------------------------------------------------------------

struct CommandArgs {
  CommonArgs common;
  std::string ship;
  std::string command;
  std::string args_json = "{}";
  unsigned long long number = 0;
  double wait_s = 3.0;
  unsigned expect = 1;
  std::string token;  ///< the daemons' control token, to sign the command with; "" unsigned
};

int run_command(const CommandArgs& a) {
  if (nlohmann::json::parse(a.args_json, nullptr, false).is_discarded()) {
    std::cerr << "echotwin bus command: --args is not JSON: " << a.args_json << "\n";
    return 2;
  }
  catch_signals();
  b::Participant p(a.common.config());
  const dds_entity_t results = p.reader(b::Topic::command_result);
  const dds_entity_t w = p.writer(b::Topic::instructor_command);
  if (wait_matched(w, a.expect, a.wait_s) < a.expect) {
    std::cerr << "echotwin bus command: fewer than " << a.expect << " daemon(s) on the bus\n";
    return 1;
  }
  const unsigned long long number = a.number ? a.number : static_cast<unsigned long long>(wall_s() * 1000.0);
  echotwin_bus_InstructorCommand c{};
  c.ship_id = b::cstr(a.ship);
  c.command_number = number;
  c.t_s = wall_s();
  c.command = b::cstr(a.command);
  c.args_json = b::cstr(a.args_json);
  // Signed with the daemons' control token (server/bus/auth.hpp); --token, else the environment's.
  std::string token = a.token;
  if (token.empty())
    if (const char* env = std::getenv("ECHOTWIN_CONTROL_TOKEN")) token = env;
  const std::string auth =
      token.empty() ? std::string() : b::sign_command(token, a.ship, number, c.t_s, a.command, a.args_json);
  c.auth = b::cstr(auth);
  if (const auto rc = dds_write(w, &c); rc < 0) {
    std::cerr << "echotwin bus command: dds_write: " << dds_strretcode(rc) << "\n";
    return 1;
  }
  // A daemon whose reader matched after the write never saw it (commands are volatile), so the
  // same command (same number) is repeated until every expected ship has answered; daemons answer
  // a repeat again without applying it twice.
  std::set<std::string> answered;
  bool all_ok = true;
  const double end = wall_s() + a.wait_s;
  double next_send = wall_s() + 0.5;
  while (!stop_requested && answered.size() < a.expect && wall_s() < end) {
    b::take_each<echotwin_bus_CommandResult>(results, [&](const echotwin_bus_CommandResult& r, const dds_sample_info_t&) {
      if (r.command_number != number || !answered.insert(r.ship_id ? r.ship_id : "").second) return;
      std::cout << b::to_json(r).dump() << '\n' << std::flush;
      all_ok = all_ok && r.ok;
    });
    if (answered.size() < a.expect && wall_s() >= next_send) {
      dds_write(w, &c);
      next_send = wall_s() + 0.5;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto got = answered.size();
  if (got < a.expect) {
    std::cerr << "echotwin bus command: " << got << " of " << a.expect << " result(s) within " << a.wait_s << " s\n";
    return 1;
  }
  return all_ok ? 0 : 3;
}

template <class F>
void guarded(F&& f) {
  int rc = 0;
  try {
    rc = f();
  } catch (const b::DdsError& e) {
    std::cerr << "echotwin bus: " << e.what() << "\n";
    rc = 1;
  }
  if (rc != 0) throw ExitStatus{rc};
}

const RegisterCommand reg([](CLI::App& root) {
  auto* bus = root.add_subcommand("bus", "The DDS bus (Cyclone DDS): tap it, publish own-ship state, send commands");
  bus->require_subcommand(1);

  auto tap = std::make_shared<TapArgs>();
  auto* t = bus->add_subcommand("tap", "Print every sample on the bus as JSON lines (latest history first)");
  add_common(t, tap->common);
  t->add_option("--topic", tap->topics, "Only these topics (repeatable): sounding, echogram_line, device_settings, "
                                        "alarm, own_ship_state, instructor_command, command_result");
  t->add_option("--ship", tap->ship, "Only samples of this ship id");
  t->add_option("--duration-s", tap->duration_s, "Stop after this long (0: until Ctrl-C)")->check(CLI::Range(0.0, 1e9));
  t->add_option("--count", tap->count, "Stop after this many lines (0: no limit)")->check(CLI::Range(0L, 1000000000L));
  t->add_flag("--samples", tap->samples, "Print echogram samples too (else their count and strongest index)");
  t->callback([tap] { guarded([&] { return run_tap(*tap); }); });

  auto st = std::make_shared<StateArgs>();
  auto* s = bus->add_subcommand("state", "Publish own-ship state (echotwin/OwnShipState), as a bridge simulator would");
  add_common(s, st->common);
  s->add_option("--ship", st->v.ship_id, "Ship id (the daemon's ship id)")->required();
  s->add_option("--source-id", st->v.source_id, "Source id (matched by the scene's inputs.sources[].tag_source)")
      ->capture_default_str();
  s->add_option("--lat", st->v.lat_deg, "Latitude (degrees, WGS 84)")->check(CLI::Range(-90.0, 90.0));
  s->add_option("--lon", st->v.lon_deg, "Longitude (degrees, WGS 84)")->check(CLI::Range(-180.0, 180.0));
  s->add_option("--heading", st->v.heading_deg, "True heading (degrees)")->check(CLI::Range(0.0, 360.0));
  s->add_option("--sog-kn", st->v.sog_kn, "Speed over ground (kn); > 0 sails straight along the course")
      ->check(CLI::Range(0.0, 60.0));
  s->add_option("--cog-deg", st->v.cog_deg, "Course over ground (degrees; default: the heading)")->check(CLI::Range(0.0, 360.0));
  s->add_option("--roll-deg", st->v.roll_deg, "Roll (degrees, + starboard down)")->check(CLI::Range(-90.0, 90.0));
  s->add_option("--pitch-deg", st->v.pitch_deg, "Pitch (degrees, + bow up)")->check(CLI::Range(-90.0, 90.0));
  s->add_option("--heave-m", st->v.heave_m, "Heave (m, + up)")->check(CLI::Range(-50.0, 50.0));
  s->add_option("--rate-hz", st->rate_hz, "States per second")->check(CLI::Range(0.01, 1000.0))->capture_default_str();
  s->add_option("--duration-s", st->duration_s, "Stop after this long (0: until Ctrl-C or --count)")->check(CLI::Range(0.0, 1e9));
  s->add_option("--count", st->count, "Stop after this many states (0: no limit)")->check(CLI::Range(0L, 1000000000L));
  s->add_option("--wait-match-s", st->wait_match_s, "Wait this long for a daemon to match before the first state")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  s->add_flag("--print", st->print, "Also print each state sent as a JSON line");
  s->add_option("--token", st->token,
                "The daemons' control token, to sign each state with (default: $ECHOTWIN_CONTROL_TOKEN; "
                "daemons with a token refuse unsigned states)");
  st->v.source_id = "BUS";
  s->callback([st] { guarded([&] { return run_state(*st); }); });

  auto cmd = std::make_shared<CommandArgs>();
  auto* c = bus->add_subcommand("command", "Send an instructor command (echotwin/InstructorCommand); print the results");
  add_common(c, cmd->common);
  c->add_option("--ship", cmd->ship, "Ship id (default: every ship on the partition)");
  c->add_option("command", cmd->command, "settings, transducer_failure, sound_speed_error, interference, scene")->required();
  c->add_option("--args", cmd->args_json, "Arguments as a JSON object, e.g. '{\"failed\": true}'")->capture_default_str();
  c->add_option("--number", cmd->number, "Command number (default: milliseconds since the epoch)");
  c->add_option("--expect", cmd->expect, "Results to wait for (one per ship addressed)")->capture_default_str();
  c->add_option("--wait-s", cmd->wait_s, "Give up after this long")->check(CLI::Range(0.1, 600.0))->capture_default_str();
  c->add_option("--token", cmd->token,
                "The daemons' control token, to sign the command with (default: $ECHOTWIN_CONTROL_TOKEN; "
                "daemons refuse unsigned commands)");
  c->callback([cmd] { guarded([&] { return run_command(*cmd); }); });
});

#else  // no DDS in this build

const RegisterCommand reg([](CLI::App& root) {
  auto* bus = root.add_subcommand("bus", "The DDS bus (not in this build: Cyclone DDS was not found)");
  bus->allow_extras();
  bus->callback([] {
    std::cerr << "echotwin bus: this build has no DDS bus (CMake found no Cyclone DDS; apt-get install cyclonedds-dev "
                 "cyclonedds-tools and rebuild)\n";
    throw ExitStatus{2};
  });
});

#endif

}  // namespace

}  // namespace echotwin::cli
