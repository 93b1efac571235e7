#pragma once
// `echotwin replay`: the daemon's pipeline (server/pipeline.hpp: the same ingest, estimator, ping
// schedule, engine, NMEA output and echogram frames) driven on a virtual clock taken from a record
// file's receive times (DESIGN §3). Deterministic: the same scene, input and seed give the same
// bytes at any speed, because nothing reads the wall clock except the pacing of --speed N.
//
// The virtual clock starts at the first datagram's receive time, where the daemon's clock starts
// when it comes up: the first ping is due then, NMEA output ticks on the whole output interval
// (1 s), as the daemon's timers do. Events at one instant run in the order datagram, ping, output.
// The replay ends with the last datagram.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/scene/scene.hpp"
#include "protocol/nmea/record_file.hpp"
#include "server/hub.hpp"
#include "server/pipeline.hpp"

namespace echotwin::server {

/// Gives every datagram without a receive time (a plain NMEA log line) one from the sentence times
/// (TAG c:, ZDA, RMC, GGA, ...) read so far, as the estimator sees them; lines before the first
/// timed sentence take its time. Receive times that go back (a clock step while recording) are
/// held at the previous one, so the virtual clock never runs backwards. Returns an error naming
/// the reason (and line) when there is no time at all.
std::optional<std::string> assign_receive_times(std::vector<protocol::RecordedDatagram>& input,
                                                const core::InputsConfig& inputs);

struct ReplayOptions {
  std::uint64_t seed = 1;   ///< as echotwind --seed: the ship's generator is seed + ship_index
  std::size_t ship_index = 0;             ///< which ship of a daemon configuration this is
  std::string ship_id = "0";
  std::vector<std::string> source_ids;    ///< TAG s: accepted (config "ships"[i].source_ids; empty = any)
  TwinConfig twin;                        ///< real versus twin (config "ships"[i].twin)
  NmeaOutputConfig nmea;
  double speed = 0.0;       ///< 0: as fast as possible; N: N times real time
};

/// Where the replay's output goes; each may be empty.
struct ReplaySinks {
  /// One output tick's sentences (CR LF framed), as the daemon's NMEA TCP clients receive them.
  std::function<void(double now_s, const std::string& sentences)> nmea;
  /// One ping's Ping-protocol frames (profile, profile6_t, echotwin_ping_info), as the echogram
  /// port sends them.
  std::function<void(double now_s, const std::string& frames)> frames;
};

struct ReplaySummary {
  std::size_t datagrams = 0;
  std::uint64_t pings = 0;
  std::uint64_t nmea_batches = 0;
  double start_s = 0.0;  ///< virtual clock at the start and at the end (s, UTC epoch)
  double end_s = 0.0;
  IngestCounters ingest;
};

/// The Hub set up as echotwind sets up the ship (engine, generator, source filter, start time).
void setup_replay_hub(Hub& hub, const ReplayOptions& options, double start_s);

/// Runs the whole input (every datagram with a receive time: call assign_receive_times first).
ReplaySummary run_replay(const core::Scene& scene, const std::vector<protocol::RecordedDatagram>& input,
                         const ReplayOptions& options, const ReplaySinks& sinks);

}  // namespace echotwin::server
