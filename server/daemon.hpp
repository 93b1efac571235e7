#pragma once
// echotwind: one io_context; UDP NMEA in, TCP NMEA out, HTTP metrics/state, a 1 Hz output timer.

#include <memory>
#include <string>
#include <vector>

#include "core/scene/scene.hpp"
#include "server/endpoint.hpp"
#include "server/input_options.hpp"

namespace echotwin::server {

struct DaemonOptions {
  core::Scene scene;
  std::string scene_label = "embedded default";
  std::vector<Endpoint> nmea_in{{"udp", "127.0.0.1", 10110}};
  UdpInputOptions nmea_in_options;  ///< multicast interface and sender allow list, for every input
  std::vector<Endpoint> nmea_out{{"tcp", "127.0.0.1", 10110}};
  std::vector<Endpoint> http{{"tcp", "127.0.0.1", 8080}};
};

/// Runs until SIGINT or SIGTERM. Returns the process exit status.
int run_daemon(const DaemonOptions& options);

}  // namespace echotwin::server
