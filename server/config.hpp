#pragma once
// The daemon's configuration as plain values (docs/operations.md "Configuration"): what the config
// file (schema "echotwin.daemon/1", server/config.cpp) and the command line (server/main.cpp) fill
// in, and run_daemon (server/daemon.hpp) takes. Reading it opens no socket and starts nothing.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/scene/scene.hpp"
#include "server/endpoint.hpp"
#include "server/input_options.hpp"
#include "server/nmea_out.hpp"
#include "server/pipeline.hpp"
#include "server/replay.hpp"
#include "server/twin.hpp"

namespace echotwin::server {

/// One own-ship: its scene (transducer, chart, device), its inputs and its publishers.
struct ShipOptions {
  std::string id;  ///< empty = its index
  core::Scene scene;
  std::string scene_label = "embedded default";
  std::vector<Endpoint> nmea_in;        ///< UDP inputs; ships may share one (then filter by source_ids)
  UdpInputOptions nmea_in_options;
  std::vector<std::string> source_ids;  ///< TAG s: accepted (empty = any)
  std::vector<Endpoint> nmea_out;       ///< TCP servers
  std::vector<Endpoint> nmea_udp_out;   ///< plain UDP datagrams to these addresses
  std::vector<SerialOutputConfig> nmea_serial_out;  ///< serial devices (server/nmea_out.hpp)
  std::vector<Iec450OutputConfig> iec450_out;
  std::vector<Endpoint> echogram_out;   ///< Ping-protocol TCP servers
  NmeaOutputConfig nmea;
  TwinConfig twin;                      ///< real versus twin (config "ships"[i]."twin")
};

struct Limits {
  /// TCP connections on every port together; 0 = the descriptor limit less room for the logbook,
  /// charts and sockets (server/net.hpp ConnectionGate::default_max_connections).
  std::size_t max_connections = 0;
  std::size_t max_connections_per_address = 64;  ///< one address on one port, every port (browsers open ~6 per host)
  std::size_t max_request_bytes = 1024;      ///< echogram client messages
  std::size_t echogram_queue_frames = 64;
  std::size_t echogram_drop_limit = 128;
  std::size_t echogram_send_buffer_bytes = 0;  ///< 0 = the kernel's autotuning (frames are kB each)
  // NMEA TCP output (server/net.hpp NmeaTcpLimits, which explains the defaults).
  std::size_t nmea_queue_buffers = 60;
  std::size_t nmea_drop_limit = 540;
  std::size_t nmea_send_buffer_bytes = 16384;  ///< 0 = the kernel's autotuning
};

struct DaemonOptions {
  // Ship 0 as the command line sets it (kept for callers from before many ships).
  core::Scene scene;
  std::string scene_label = "embedded default";
  std::vector<Endpoint> nmea_in{{"udp", "127.0.0.1", 10110}};
  UdpInputOptions nmea_in_options;  ///< multicast interface and sender allow list, for every input
  std::vector<Endpoint> nmea_out{{"tcp", "127.0.0.1", 10110}};
  std::vector<Endpoint> http{{"tcp", "127.0.0.1", 8080}};
  // --- issue 7 ---
  std::vector<Endpoint> echogram_out{{"tcp", "127.0.0.1", 10111}};
  std::vector<Endpoint> nmea_udp_out;
  std::vector<SerialOutputConfig> nmea_serial_out;
  std::vector<Iec450OutputConfig> iec450_out;
  NmeaOutputConfig nmea;
  std::string ship0_id = "0";
  std::vector<std::string> ship0_source_ids;
  TwinConfig ship0_twin;
  /// Further ships (config "ships"[1..]); ship 0 is the fields above.
  std::vector<ShipOptions> more_ships;
  std::string control_token;
  /// Where browser requests may come from (docs/operations.md "Where requests come from"): Host
  /// names besides IP literals and localhost, and origins besides the console's own.
  std::vector<std::string> http_allowed_hosts;
  std::vector<std::string> http_allowed_origins;
  Limits limits;
  std::string logbook_path;  ///< empty = no logbook
  double logbook_retention_s = 12 * 3600.0;
  unsigned engine_threads = 0;  ///< 0 = hardware threads - 1 (at least 1)
  /// Writer threads of the client fan-out besides the io thread (server/fanout.hpp; config
  /// "fanout_threads", --fanout-threads); 0 = hardware threads - 1 (at least 1).
  unsigned fanout_threads = 0;
  std::uint64_t seed = 1;       ///< each ship's generator: seed + ship index
  /// The degradation policy on missed deadlines (server/demand.hpp DegradeStep); false keeps every
  /// ship at its scene's level however late its pings run (config "degrade").
  bool degrade = true;
  /// --play FILE (config "play"): a recording is the input of every ship, in place of nmea_in,
  /// on a virtual clock (server/playback.hpp). Empty path: live, on the wall clock.
  PlaybackOptions play;

  std::vector<ShipOptions> ships() const;  ///< ship 0 from the fields above, then more_ships
};

/// A configuration error: names the file, the JSON pointer and the reason (STYLE.md "Errors").
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string pointer, std::string reason);
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, pointer_, reason_;
};

/// Reads the daemon config (JSON, schema "echotwin.daemon/1", docs/operations.md) into options;
/// keys it does not give keep their values. Throws ConfigError (scene errors are wrapped with the
/// config pointer of the ship's "scene").
void apply_config_text(DaemonOptions& options, const std::string& json_text, const std::string& file,
                       const std::string& base_dir);
void apply_config_file(DaemonOptions& options, const std::string& path);
/// ECHOTWIN_CONTROL_TOKEN, or the file ECHOTWIN_CONTROL_TOKEN_FILE names (one trailing newline
/// dropped), replaces the config's control_token; unset or empty leaves it. Throws ConfigError.
void apply_control_token_environment(DaemonOptions& options);

}  // namespace echotwin::server
