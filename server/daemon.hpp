#pragma once
// echotwind: one io_context; UDP NMEA in, TCP NMEA out, HTTP metrics/state, a 1 Hz output timer.

#include <memory>
#include <string>
#include <vector>

#include "core/scene/scene.hpp"
#include "server/endpoint.hpp"

namespace echotwin::server {

struct DaemonOptions {
  core::Scene scene;
  std::string scene_label = "embedded default";
  std::vector<Endpoint> nmea_in{{"udp", "127.0.0.1", 10110}};
  std::vector<Endpoint> nmea_out{{"tcp", "127.0.0.1", 10110}};
  std::vector<Endpoint> http{{"tcp", "127.0.0.1", 8080}};
};

/// Runs until SIGINT or SIGTERM. Returns the process exit status.
int run_daemon(const DaemonOptions& options);

}  // namespace echotwin::server
