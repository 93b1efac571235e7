// echotwin replay --scene S --input FILE: the daemon's pipeline on a virtual clock
// (server/replay.hpp, DESIGN §3): the NMEA the daemon would have sent and its echogram frames,
// from a record file (docs/protocol.md "Record files") or a plain NMEA log.

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "clients/cli/command.hpp"
#include "core/scene/scene.hpp"
#include "protocol/ping/frame.hpp"
#include "protocol/ping/messages.hpp"
#include "server/daemon.hpp"
#include "server/replay.hpp"

namespace echotwin::cli {

namespace {

struct ReplayArgs {
  std::string scene_path;
  std::string input;
  std::string nmea_out;
  std::string frames_out;
  std::string frames_format = "json";
  std::string speed = "asap";
  std::uint64_t seed = 1;
  bool seed_given = false;
  std::string config_path;
  std::string ship = "0";
};

/// "asap" -> 0; a number > 0 -> itself; else nullopt.
std::optional<double> parse_speed(const std::string& s) {
  if (s == "asap") return 0.0;
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size() && v > 0.0 && v <= 1e6) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

int run_replay_cmd(const ReplayArgs& a) {
  // The ingest logs rejected input (rate-limited) as the daemon does; on stderr, so that
  // --nmea-out - / --frames-out - keep stdout to the output alone.
  spdlog::set_default_logger(spdlog::stderr_color_mt("replay"));
  spdlog::set_pattern("echotwin replay: %l: %v");
  // The ship as echotwind would run it: from the daemon configuration when one is given (scene,
  // NMEA output set and rate, source filter, seed), else ship 0 with the daemon's defaults.
  server::DaemonOptions daemon;
  server::ShipOptions ship;
  std::size_t ship_index = 0;
  try {
    daemon.scene = core::embedded_default_scene();
    if (!a.config_path.empty()) server::apply_config_file(daemon, a.config_path);
    const auto ships = daemon.ships();
    bool found = false;
    for (std::size_t i = 0; i < ships.size() && !found; ++i) {
      if (ships[i].id == a.ship || std::to_string(i) == a.ship) {
        ship = ships[i];
        ship_index = i;
        found = true;
      }
    }
    if (!found) {
      std::cerr << "echotwin replay: no ship '" << a.ship << "' in " << (a.config_path.empty() ? "the defaults" : a.config_path)
                << "; ships:";
      for (std::size_t i = 0; i < ships.size(); ++i) std::cerr << " " << i << " (" << ships[i].id << ")";
      std::cerr << "\n";
      return 2;
    }
    if (!a.scene_path.empty()) ship.scene = core::load_scene_file(a.scene_path);
  } catch (const core::SceneError& e) {
    std::cerr << "echotwin replay: " << e.what() << "\n";
    return 2;
  } catch (const server::ConfigError& e) {
    std::cerr << "echotwin replay: config: " << e.what() << "\n";
    return 2;
  }
  const core::Scene& scene = ship.scene;
  auto loaded = server::load_recording(a.input, scene.inputs);
  if (!loaded) {
    std::cerr << "echotwin replay: " << loaded.error() << "\n";
    return 2;
  }
  const auto input = std::move(loaded).value();
  // Outputs are opened only once the input has been read whole: a bad file changes nothing.
  const auto open = [](const std::string& path, std::FILE*& f) {
    if (path.empty()) return true;
    f = path == "-" ? stdout : std::fopen(path.c_str(), "wb");
    if (!f) std::cerr << "echotwin replay: cannot write '" << path << "': " << std::strerror(errno) << "\n";
    return f != nullptr;
  };
  std::FILE* nmea = nullptr;
  std::FILE* frames = nullptr;
  if (!open(a.nmea_out, nmea)) return 2;
  if (!open(a.frames_out, frames)) {
    if (nmea && nmea != stdout) {
      std::fclose(nmea);
      std::remove(a.nmea_out.c_str());  // created a moment ago: leave nothing behind
    }
    return 2;
  }

  server::ReplayOptions o;
  o.seed = a.seed_given ? a.seed : daemon.seed;
  o.ship_index = ship_index;
  o.ship_id = ship.id;
  o.source_ids = ship.source_ids;
  o.twin = ship.twin;
  o.nmea = ship.nmea;
  o.speed = *parse_speed(a.speed);
  server::ReplaySinks sinks;
  bool write_failed = false;
  const auto put = [&](std::FILE* f, const std::string& s) {
    if (std::fwrite(s.data(), 1, s.size(), f) != s.size()) write_failed = true;
  };
  if (nmea) sinks.nmea = [&](double, const std::string& s) { put(nmea, s); };
  if (frames) {
    if (a.frames_format == "ping") {
      sinks.frames = [&](double, const std::string& s) { put(frames, s); };
    } else {
      sinks.frames = [&](double, const std::string& s) {
        // The same JSON lines as `echotwin tap` prints for these frames.
        protocol::ping::FrameDecoder dec;
        dec.feed(s);
        while (auto f = dec.next()) put(frames, protocol::ping::frame_to_json(*f) + "\n");
      };
    }
  }
  const auto sum = server::run_replay(scene, input, o, sinks);
  for (std::FILE* f : {nmea, frames}) {
    if (!f) continue;
    if (std::fflush(f) != 0) write_failed = true;
    if (f != stdout && std::fclose(f) != 0) write_failed = true;
  }
  std::fprintf(stderr,
               "echotwin replay: %zu datagrams (%llu sentences accepted, %llu rejected), %llu pings, %llu NMEA "
               "outputs, %.3f s of input\n",
               sum.datagrams, static_cast<unsigned long long>(sum.ingest.accepted),
               static_cast<unsigned long long>(sum.ingest.rejected_total()), static_cast<unsigned long long>(sum.pings),
               static_cast<unsigned long long>(sum.nmea_batches), sum.end_s - sum.start_s);
  if (write_failed) {
    std::cerr << "echotwin replay: writing an output failed: " << std::strerror(errno) << "\n";
    return 1;
  }
  return 0;
}

const RegisterCommand reg([](CLI::App& root) {
  auto args = std::make_shared<ReplayArgs>();
  auto* sub = root.add_subcommand("replay", "Run the daemon pipeline on a virtual clock over a record file or NMEA log");
  sub->add_option("--scene", args->scene_path, "Scene file (default: the embedded scene)")->check(CLI::ExistingFile);
  sub->add_option("--input", args->input, "Record file (echotwin record) or plain NMEA log, one sentence per line")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--nmea-out", args->nmea_out, "Write the NMEA output the daemon would have sent ('-' = stdout)");
  sub->add_option("--frames-out", args->frames_out, "Write the echogram frames ('-' = stdout)");
  sub->add_option("--frames-format", args->frames_format,
                  "json: one JSON line per Ping-protocol frame, as `echotwin tap`; ping: the frames' bytes")
      ->check(CLI::IsMember({"json", "ping"}))
      ->capture_default_str();
  auto* seed = sub->add_option("--seed", args->seed, "Seed of the ships' generators (as echotwind --seed; ship i uses "
                                                    "seed + i; default: the config's, else 1)");
  sub->add_option("--config", args->config_path, "Daemon configuration (echotwin.daemon/1) whose ship to run: its "
                                                 "scene, NMEA output, source filter, seed")
      ->check(CLI::ExistingFile);
  sub->add_option("--ship", args->ship, "Which ship of --config: an id or an index")->capture_default_str();
  sub->add_option("--speed", args->speed, "asap (as fast as possible) or N times real time")
      ->check([](const std::string& v) { return parse_speed(v) ? std::string{} : "'" + v + "' is not asap or a number > 0"; })
      ->capture_default_str();
  sub->callback([args, seed] {
    args->seed_given = seed->count() > 0;
    const int rc = run_replay_cmd(*args);
    if (rc != 0) throw ExitStatus{rc};
  });
});

}  // namespace

}  // namespace echotwin::cli
