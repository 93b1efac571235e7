// echotwin feed: a stand-in bridge simulator. Sails the scene's (or a route file's) route at a
// given speed and sends GGA, RMC and HDT over UDP at a given rate, each sentence in its own
// datagram as Bridge Command does, or all in one with --one-datagram.

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "clients/cli/command.hpp"
#include "clients/cli/udp_sender.hpp"
#include "core/scene/json_reader.hpp"
#include "core/scene/scene.hpp"
#include "core/ship/route.hpp"
#include "protocol/nmea/gga.hpp"
#include "protocol/nmea/hdt.hpp"
#include "protocol/nmea/rmc.hpp"

namespace echotwin::cli {

namespace {

std::atomic<bool> stop_requested{false};

struct FeedArgs {
  std::string scene_path;
  std::string route_path;
  std::vector<std::string> to{"udp://127.0.0.1:10110"};  ///< every datagram goes to each
  double rate_hz = 1.0;
  double speed_kn = -1.0;  // <0: from the route
  double duration_s = 0.0;  // 0: until interrupted (or the end of a non-looping route)
  double start_m = 0.0;
  bool one_datagram = false;
  bool print = false;
};

/// A route file: {"speed_kn": 8, "loop": true, "waypoints": [[lat, lon], ...]}.
core::RouteConfig load_route_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::SceneError(path, "", "cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  // A route file is the scene's "route" object on its own: reuse the scene's strict reader.
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw core::SceneError(path, "", std::string("not valid JSON: ") + e.what());
  }
  nlohmann::json wrapper = {{"schema", "echotwin.scene/1"}, {"route", j}};
  try {
    return core::parse_scene(wrapper.dump(), path, ".").route;
  } catch (const core::SceneError& e) {
    // Strip the wrapper's "/route" prefix so the pointer names the key in the route file.
    std::string ptr = e.pointer();
    if (ptr.rfind("/route", 0) == 0) ptr = ptr.substr(6);
    throw core::SceneError(path, ptr, e.reason());
  }
}

int run_feed(const FeedArgs& a) {
  core::RouteConfig rc;
  try {
    if (!a.route_path.empty()) rc = load_route_file(a.route_path);
    else if (!a.scene_path.empty()) rc = core::load_scene_file(a.scene_path).route;
    else rc = core::embedded_default_scene().route;
  } catch (const core::SceneError& e) {
    std::cerr << "echotwin feed: " << e.what() << "\n";
    return 2;
  }
  if (rc.waypoints.size() < 2) {
    std::cerr << "echotwin feed: the scene has no route (route.waypoints); give --route FILE\n";
    return 2;
  }
  const double speed_kn = a.speed_kn >= 0 ? a.speed_kn : rc.speed_kn;
  const core::Route route(rc);

  std::vector<std::unique_ptr<UdpSender>> senders;
  for (const auto& to : a.to) {
    const auto sep = to.find("://");
    const std::string hostport = sep == std::string::npos ? to : to.substr(sep + 3);
    if (sep != std::string::npos && to.substr(0, sep) != "udp") {
      std::cerr << "echotwin feed: --to must be udp://HOST:PORT, got '" << to << "'\n";
      return 2;
    }
    const auto colon = hostport.rfind(':');
    if (colon == std::string::npos) {
      std::cerr << "echotwin feed: --to must be udp://HOST:PORT, got '" << to << "'\n";
      return 2;
    }
    unsigned port = 0;
    try {
      port = static_cast<unsigned>(std::stoul(hostport.substr(colon + 1)));
    } catch (const std::exception&) {
      port = 0;
    }
    if (port == 0 || port > 65535) {
      std::cerr << "echotwin feed: bad port in --to '" << to << "'\n";
      return 2;
    }
    senders.push_back(std::make_unique<UdpSender>(hostport.substr(0, colon), port));
  }
  // The same bytes to every destination (a daemon and `echotwin record`, say).
  const auto send = [&](const std::string& d) {
    for (auto& s : senders) s->send(d);
  };

  std::signal(SIGINT, [](int) { stop_requested = true; });
  std::signal(SIGTERM, [](int) { stop_requested = true; });

  using clock = std::chrono::system_clock;
  const auto t0 = clock::now();
  const auto period = std::chrono::duration<double>(1.0 / a.rate_hz);
  const double speed_mps = core::knots_to_mps(speed_kn);
  std::cerr << "echotwin feed: sailing " << static_cast<long>(route.length_m()) << " m of route at " << speed_kn
            << " kn, " << a.rate_hz << " Hz, to";
  for (const auto& to : a.to) std::cerr << " " << to;
  std::cerr << "\n";
  for (long n = 0; !stop_requested; ++n) {
    const auto due = t0 + std::chrono::duration_cast<clock::duration>(period * static_cast<double>(n));
    std::this_thread::sleep_until(due);
    if (stop_requested) break;
    const double elapsed_s = std::chrono::duration<double>(due - t0).count();
    if (a.duration_s > 0 && elapsed_s > a.duration_s) break;
    const auto pose = route.pose_at(a.start_m + speed_mps * elapsed_s);
    const double t_s = std::chrono::duration<double>(due.time_since_epoch()).count();
    const double tod = std::fmod(t_s, 86400.0);

    protocol::Gga gga;
    gga.utc_time_of_day_s = tod;
    gga.position = pose.position;
    gga.quality = 1;
    gga.satellites = 10;
    gga.hdop = 0.9;
    gga.altitude_m = 0.0;
    gga.geoid_separation_m = 50.0;
    protocol::Rmc rmc;
    rmc.utc_time_of_day_s = tod;
    rmc.valid = true;
    rmc.position = pose.position;
    rmc.sog_kn = pose.finished ? 0.0 : speed_kn;
    rmc.cog_deg = pose.heading_deg;
    rmc.date = protocol::utc_date_of(t_s);
    rmc.mode = 'A';
    protocol::Hdt hdt;
    hdt.heading_deg = pose.heading_deg;

    const std::string sentences[] = {protocol::format_gga(gga), protocol::format_rmc(rmc), protocol::format_hdt(hdt)};
    if (a.one_datagram) {
      send(sentences[0] + sentences[1] + sentences[2]);
    } else {
      for (const auto& s : sentences) send(s);
    }
    if (a.print) {
      for (const auto& s : sentences) std::cout << s;
      std::cout.flush();
    }
    if (pose.finished) break;
  }
  return 0;
}

const RegisterCommand reg([](CLI::App& root) {
  auto args = std::make_shared<FeedArgs>();
  auto* sub = root.add_subcommand("feed", "Stand-in bridge simulator: sail a route, send GGA/RMC/HDT over UDP");
  auto* scene = sub->add_option("--scene", args->scene_path, "Scene file whose route to sail (default: embedded scene)")
                    ->check(CLI::ExistingFile);
  sub->add_option("--route", args->route_path, "Route file: {\"speed_kn\":..,\"loop\":..,\"waypoints\":[[lat,lon],..]}")
      ->check(CLI::ExistingFile)
      ->excludes(scene);
  sub->add_option("--to", args->to, "Destination, udp://HOST:PORT (repeatable: each datagram goes to every one)")
      ->capture_default_str();
  sub->add_option("--rate-hz", args->rate_hz, "Sentences of each kind per second")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  sub->add_option("--speed-kn", args->speed_kn, "Speed through the route (default: the route's)")
      ->check(CLI::Range(0.0, 60.0));
  sub->add_option("--duration-s", args->duration_s, "Stop after this long (0: run until Ctrl-C)")
      ->check(CLI::Range(0.0, 1e9));
  sub->add_option("--start-m", args->start_m, "Start this far along the route (m)")->check(CLI::Range(0.0, 1e9));
  sub->add_flag("--one-datagram", args->one_datagram, "Send the three sentences in one datagram");
  sub->add_flag("--print", args->print, "Also print what is sent on stdout");
  sub->callback([args] {
    const int rc = run_feed(*args);
    if (rc != 0) throw ExitStatus{rc};
  });
});

}  // namespace

}  // namespace echotwin::cli
