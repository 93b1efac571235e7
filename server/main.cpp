// echotwind: the echo-sounder simulator daemon.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "core/chart/chart_stack.hpp"
#include "core/scene/scene.hpp"
#include "echotwin_version.hpp"
#include "server/config.hpp"
#include "server/daemon.hpp"
#ifdef ECHOTWIN_WITH_DDS
#include "server/bus/adapter.hpp"
#endif

namespace {

std::vector<echotwin::server::Endpoint> endpoints(const std::vector<std::string>& texts, const char* scheme,
                                                  const char* allowed, const char* flag) {
  std::vector<echotwin::server::Endpoint> out;
  for (const auto& t : texts) {
    auto e = echotwin::server::parse_endpoint(t, scheme, allowed);
    if (!e) throw CLI::ValidationError(flag, "'" + t + "' is not " + std::string(scheme) + "://ADDR:PORT");
    out.push_back(*e);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"echotwind: networked echo-sounder simulator daemon (FE-800 class)", "echotwind"};
  app.set_version_flag("--version", std::string("echotwind ") + echotwin::version_line, "Print the version and git revision");
  std::string scene_path, config_path, logbook_path;
  std::vector<std::string> nmea_in{"udp://127.0.0.1:10110"};
  std::vector<std::string> nmea_out{"tcp://127.0.0.1:10110"};
  std::vector<std::string> nmea_udp_out;
  std::vector<std::string> iec450_out;
  std::vector<std::string> echogram_out{"tcp://127.0.0.1:10111"};
  std::vector<std::string> http{"127.0.0.1:8080"};
  std::vector<std::string> sentences;
  std::string iec450_source = "SD0001";
  std::string log_level = "info";
  unsigned engine_threads = 0;
  unsigned fanout_threads = 0;
  std::uint64_t seed = 1;
  bool no_degrade = false;
  app.add_option("--config", config_path, "Daemon configuration (JSON, echotwin.daemon/1, docs/operations.md); "
                                          "the flags below override its ship 0")
      ->check(CLI::ExistingFile);
  app.add_option("--scene", scene_path, "Scene file (JSON, echotwin.scene/1); default: the embedded scene")
      ->check(CLI::ExistingFile);
  auto* o_in = app.add_option("--nmea-in", nmea_in,
                 "NMEA / IEC 61162-450 input, udp://ADDR:PORT; a multicast ADDR (239.192.0.4) is joined (repeatable)")
      ->capture_default_str();
  echotwin::server::UdpInputOptions in_opts;
  auto* o_iface = app.add_option("--nmea-in-interface", in_opts.multicast_interface,
                 "Local interface address on which to join multicast inputs (default: the kernel's choice)");
  auto* o_allow = app.add_option("--nmea-allow", in_opts.allow,
                 "Accept input datagrams only from this sender address (repeatable; default: any)");
  auto* o_out = app.add_option("--nmea-out", nmea_out, "NMEA output server, tcp://ADDR:PORT, or udp://ADDR:PORT for "
                                                  "datagrams to that address (a broadcast one too), or "
                                                  "serial://DEVICE?baud=4800&framing=8N1 (repeatable)")
      ->capture_default_str();
  auto* o_450 = app.add_option("--iec450-out", iec450_out,
                 "IEC 61162-450 output, GROUP:PORT (e.g. 239.192.0.4:60004, or a unicast ADDR:PORT) (repeatable)");
  auto* o_450s = app.add_option("--iec450-source", iec450_source, "SFI (TAG s:) of the -450 output")->capture_default_str();
  auto* o_sent = app.add_option("--sentences", sentences, "NMEA depth sentences sent, from DPT DBT DBS DBK (default: all)");
  auto* o_echo = app.add_option("--echogram-out", echogram_out, "Echogram server (Ping protocol), tcp://ADDR:PORT, or udp://ADDR:PORT "
                                                              "for a Ping device's UDP behaviour (ping-python, Ping Viewer) (repeatable)")
      ->capture_default_str();
  auto* o_http = app.add_option("--http", http, "HTTP server (console, API, metrics), ADDR:PORT (repeatable)")->capture_default_str();
  auto* o_log = app.add_option("--logbook", logbook_path, "Logbook file (SQLite); default: the config's, else none");
  auto* o_threads = app.add_option("--engine-threads", engine_threads, "Engine worker threads (0 = cores - 1)");
  auto* o_fanout = app.add_option("--fanout-threads", fanout_threads,
                                  "Writer threads for the clients' sockets besides the io thread (0 = cores - 1)")
                       ->check(CLI::Range(0u, 256u));
  auto* o_seed = app.add_option("--seed", seed, "Seed of the ships' generators (ship i uses seed + i)");
  app.add_flag("--no-degrade", no_degrade,
               "Keep every ship at its scene's level when pings miss their deadlines (no degradation policy)");
  std::string play_path, play_speed = "1";
  bool play_paused = false;
  auto* o_play = app.add_option("--play", play_path,
                 "Play a recording (echotwin record, or a plain NMEA log) as the input of every ship, in place of "
                 "--nmea-in, on a virtual clock; pause and seek through /api/playback or the console")
      ->check(CLI::ExistingFile);
  auto* o_play_speed = app.add_option("--play-speed", play_speed, "Playback speed: N times real time (0.01..10000), or asap")
      ->capture_default_str();
  auto* o_play_paused = app.add_flag("--play-paused", play_paused, "Start the playback paused");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();

#ifdef ECHOTWIN_WITH_DDS
  // The DDS bus (server/bus/, docs/operations.md "DDS bus and deployment"): joined only when asked.
  echotwin::server::bus::BusOptions bus_opts;
  auto* o_bus_domain = app.add_option("--bus-domain", bus_opts.bus.domain, "Join the DDS bus on this domain (0..232)")
                           ->check(CLI::Range(0, 232));
  auto* o_bus_part = app.add_option("--bus-partition", bus_opts.bus.partition,
                                    "DDS partition of the exercise (joins the bus on domain 0 unless --bus-domain)");
  app.add_option("--bus-sensor-id", bus_opts.sensor_id, "The sounder's id on the bus")->capture_default_str();
#endif
  app.footer("Environment:\n  ECHOTWIN_CONTROL_TOKEN       the control token (8 characters or more); replaces the config's\n"
             "  ECHOTWIN_CONTROL_TOKEN_FILE  a file holding it (a container secret, a systemd credential)");
  echotwin::server::DaemonOptions opts;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    if (rc != 0) std::cerr << app.help();
    return rc;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %^%l%$ %v", spdlog::pattern_time_type::utc);
  echotwin::core::set_chart_load_log([](const std::string& line) { spdlog::info("{}", line); });
  // The daemon sounds from its first ping: the corridor grid is built beside it (core/chart/chart_stack.hpp).
  echotwin::core::set_chart_grid_in_background(true);
  try {
    opts.scene = echotwin::core::embedded_default_scene();
    if (!config_path.empty()) echotwin::server::apply_config_file(opts, config_path);
    echotwin::server::apply_control_token_environment(opts);
    if (!scene_path.empty()) {
      opts.scene = echotwin::core::load_scene_file(scene_path);
      opts.scene_label = scene_path;
    }
  } catch (const echotwin::core::SceneError& e) {
    spdlog::error("scene: {}", e.what());
    return 2;
  } catch (const echotwin::server::ConfigError& e) {
    spdlog::error("config: {}", e.what());
    return 2;
  }
  try {
    // A flag given on the command line replaces the config's value; defaults apply only without a config.
    const bool cfg = !config_path.empty();
    if (o_in->count() || !cfg) opts.nmea_in = endpoints(nmea_in, "udp", "udp", "--nmea-in");
    if (o_iface->count()) opts.nmea_in_options.multicast_interface = in_opts.multicast_interface;
    if (o_allow->count()) opts.nmea_in_options.allow = in_opts.allow;
    if (o_out->count() || !cfg) {
      std::vector<std::string> tcp, udp;
      opts.nmea_serial_out.clear();
      for (const auto& t : nmea_out) {
        if (t.rfind("serial://", 0) == 0) {
          std::string why;
          auto c = echotwin::server::parse_serial_output(t, &why);
          if (!c) throw CLI::ValidationError("--nmea-out", why);
          opts.nmea_serial_out.push_back(*c);
          continue;
        }
        (t.rfind("udp://", 0) == 0 ? udp : tcp).push_back(t);
      }
      opts.nmea_out = endpoints(tcp, "tcp", "tcp", "--nmea-out");
      if (!udp.empty() || o_out->count()) opts.nmea_udp_out = endpoints(udp, "udp", "udp", "--nmea-out");
    }
    if (o_450->count()) {
      opts.iec450_out.clear();
      for (const auto& e : endpoints(iec450_out, "udp", "udp", "--iec450-out")) {
        echotwin::server::Iec450OutputConfig c;
        c.group = e.address;
        c.port = e.port;
        c.source_id = iec450_source;
        opts.iec450_out.push_back(c);
      }
    } else if (o_450s->count()) {
      for (auto& c : opts.iec450_out) c.source_id = iec450_source;
    }
    if (o_sent->count()) {
      for (const auto& s : sentences)
        if (s != "DPT" && s != "DBT" && s != "DBS" && s != "DBK")
          throw CLI::ValidationError("--sentences", "'" + s + "' is not DPT, DBT, DBS or DBK");
      opts.nmea.sentences = sentences;
    }
    if (o_echo->count() || !cfg) opts.echogram_out = endpoints(echogram_out, "tcp", "tcp,udp", "--echogram-out");
    if (o_http->count() || !cfg) opts.http = endpoints(http, "tcp", "tcp,http", "--http");
    if (o_log->count()) opts.logbook_path = logbook_path;
    if (o_threads->count()) opts.engine_threads = engine_threads;
    if (o_fanout->count()) opts.fanout_threads = fanout_threads;
    if (o_seed->count()) opts.seed = seed;
    if (no_degrade) opts.degrade = false;
    if (o_play->count()) opts.play.path = play_path;
    if (o_play_speed->count()) {
      if (play_speed == "asap") {
        opts.play.speed = 0.0;
      } else {
        // A plain decimal number (strtod would also take " 5", "0x10" or "inf").
        const bool decimal = !play_speed.empty() &&
                             play_speed.find_first_not_of("0123456789.") == std::string::npos;
        const double v = decimal ? std::strtod(play_speed.c_str(), nullptr) : 0.0;
        if (!decimal || !(v >= 0.01 && v <= 10000.0))
          throw CLI::ValidationError("--play-speed", "'" + play_speed + "' is not asap or a number 0.01..10000");
        opts.play.speed = v;
      }
    }
    if (o_play_paused->count()) opts.play.paused = play_paused;
    if ((o_play_speed->count() || o_play_paused->count()) && opts.play.path.empty())
      throw CLI::ValidationError("--play-speed/--play-paused", "need --play FILE (or the config's \"play\")");
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  echotwin::server::DaemonExtension extension;
#ifdef ECHOTWIN_WITH_DDS
  if (o_bus_domain->count() || o_bus_part->count())
    extension = [bus_opts](boost::asio::io_context& io, const echotwin::server::Fleet& fleet) {
      return std::shared_ptr<void>(std::make_shared<echotwin::server::bus::BusAdapter>(io, fleet, bus_opts));
    };
#endif
  return echotwin::server::run_daemon(opts, extension);
}
