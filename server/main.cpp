// echotwind: the echo-sounder simulator daemon.

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "core/scene/scene.hpp"
#include "server/daemon.hpp"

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
  std::string scene_path;
  std::vector<std::string> nmea_in{"udp://127.0.0.1:10110"};
  std::vector<std::string> nmea_out{"tcp://127.0.0.1:10110"};
  std::vector<std::string> http{"127.0.0.1:8080"};
  std::string log_level = "info";
  app.add_option("--scene", scene_path, "Scene file (JSON, echotwin.scene/1); default: the embedded scene")
      ->check(CLI::ExistingFile);
  app.add_option("--nmea-in", nmea_in,
                 "NMEA / IEC 61162-450 input, udp://ADDR:PORT; a multicast ADDR (239.192.0.4) is joined (repeatable)")
      ->capture_default_str();
  echotwin::server::UdpInputOptions in_opts;
  app.add_option("--nmea-in-interface", in_opts.multicast_interface,
                 "Local interface address on which to join multicast inputs (default: the kernel's choice)");
  app.add_option("--nmea-allow", in_opts.allow,
                 "Accept input datagrams only from this sender address (repeatable; default: any)");
  app.add_option("--nmea-out", nmea_out, "NMEA output server, tcp://ADDR:PORT (repeatable)")->capture_default_str();
  app.add_option("--http", http, "HTTP server (metrics, state), ADDR:PORT (repeatable)")->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();

  echotwin::server::DaemonOptions opts;
  try {
    app.parse(argc, argv);
    opts.nmea_in = endpoints(nmea_in, "udp", "udp", "--nmea-in");
    opts.nmea_in_options = in_opts;
    opts.nmea_out = endpoints(nmea_out, "tcp", "tcp", "--nmea-out");
    opts.http = endpoints(http, "tcp", "tcp,http", "--http");
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    if (rc != 0) std::cerr << app.help();
    return rc;
  }

  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %^%l%$ %v", spdlog::pattern_time_type::utc);
  try {
    if (scene_path.empty()) {
      opts.scene = echotwin::core::embedded_default_scene();
    } else {
      opts.scene = echotwin::core::load_scene_file(scene_path);
      opts.scene_label = scene_path;
    }
  } catch (const echotwin::core::SceneError& e) {
    spdlog::error("scene: {}", e.what());
    return 2;
  }
  return echotwin::server::run_daemon(opts);
}
