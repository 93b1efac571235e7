#pragma once
// The daemon's shared state, owned by the io_context thread: scene, chart, own-ship state, the
// latest sounding and every counter. Sessions read it; only handlers on that thread touch it.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/chart/chart_stack.hpp"
#include "core/detection/bottom_detector.hpp"
#include "core/echo/ping.hpp"
#include "core/scene/scene.hpp"
#include "core/ship/own_ship.hpp"
#include "core/sounder/device.hpp"
#include "core/sounder/sounding.hpp"
#include "server/faults.hpp"
#include "server/demand.hpp"
#include "server/ingest.hpp"
#include "server/metrics.hpp"
#include "server/publisher.hpp"
#include "server/twin.hpp"

namespace echotwin::server {

struct OutputCounters {
  std::uint64_t nmea_clients = 0;
  std::uint64_t nmea_clients_total = 0;
  std::uint64_t nmea_clients_dropped = 0;  ///< disconnected past the queue limit (not reading)
  std::uint64_t nmea_buffers_dropped = 0;  ///< oldest output ticks discarded from slow clients' queues
  std::uint64_t nmea_queue_depth_max = 0;  ///< deepest TCP client queue at the last tick (buffers)
  std::uint64_t nmea_sentences = 0;        ///< sentences put on the wire, summed over clients
  std::uint64_t nmea_bytes = 0;
  std::uint64_t nmea_udp_datagrams = 0;    ///< UDP unicast and -450 multicast datagrams sent
  std::uint64_t nmea_udp_bytes = 0;
  std::uint64_t nmea_udp_errors = 0;
  std::uint64_t soundings = 0;
  std::uint64_t http_requests = 0;
  std::uint64_t pings = 0;                 ///< pings run through the engine (or the chart sounding)
  std::uint64_t pings_skipped_busy = 0;    ///< ping times that came while the previous ping still ran
  std::uint64_t pings_disabled = 0;        ///< ping times skipped with transmission off
  double engine_seconds_total = 0.0;       ///< engine + detection time summed over pings (s)
  double engine_seconds_last = 0.0;
  DurationHistogram ping_duration;         ///< engine + detection time per ping (s), for /metrics
  std::uint64_t echogram_clients = 0;
  std::uint64_t echogram_clients_total = 0;
  std::uint64_t echogram_clients_dropped = 0;  ///< disconnected past the queue limit
  std::uint64_t echogram_frames = 0;       ///< frames written, summed over clients
  std::uint64_t echogram_bytes = 0;
  std::uint64_t echogram_frames_dropped = 0;  ///< oldest frames discarded from slow clients' queues
  std::uint64_t echogram_queue_depth_max = 0; ///< deepest client queue right now (frames)
  std::uint64_t control_requests = 0;      ///< control requests applied (any client kind)
  std::uint64_t control_refused = 0;       ///< refused: bad value or no token
  std::uint64_t connections_refused = 0;   ///< over the per-address connection limit
  std::uint64_t client_protocol_errors = 0;   ///< bad frames or oversized messages from clients
  std::uint64_t alarms_raised = 0;
  std::uint64_t logbook_rows = 0;
  std::uint64_t logbook_errors = 0;
  std::uint64_t bus_commands_refused = 0;  ///< DDS bus instructor commands refused: not signed (server/bus/auth.hpp)
};

/// A ping as a closure (tests, tools): the daemon's publishers implement Publisher instead
/// (server/publisher.hpp) and register in hub.publishers. Called after the publishers.
using PingListener = std::function<void(const std::shared_ptr<const core::Ping>&, const core::Sounding&)>;
/// A settings change as a closure (tests, tools); publishers override Publisher::on_settings.
using SettingsListener = std::function<void(const nlohmann::json& settings)>;

/// The outcome of a control request: applied, or refused with a reason naming the key.
struct ControlOutcome {
  bool ok = false;
  std::string error;  ///< e.g. "/gain: 12 outside 0..9"; empty when ok
};

/// A playback: a record file driving the daemon in place of its input sockets and wall-clock
/// timers (server/playback.hpp, `echotwind --play`). The HTTP API and the console reach it here.
class PlaybackControl {
 public:
  virtual ~PlaybackControl() = default;
  /// The daemon clock during a playback: the virtual time (s, UTC epoch) the recording is at.
  virtual double now_s() const = 0;
  /// file, start_s, end_s, position_s, speed (a number, or "asap"), paused, ended, datagrams,
  /// datagrams_fed, seeks (docs/operations.md "Playing a recording in the daemon").
  virtual nlohmann::json status() const = 0;
  /// {"paused": bool, "speed": N|"asap", "seek_s": T | "seek_by_s": dT}: all or nothing; a bad
  /// key or value refuses the whole request with "/key: reason".
  virtual ControlOutcome control(const nlohmann::json& request) = 0;
  // After an accepted control, publish_playback tells every ship's publishers (on_playback).
};

/// What the device does apart from the scene's DeviceConfig (hub.scene.device holds range, shift,
/// gain, modes, alarm depth): transmission on/off and a ping interval the user asked for.
struct DeviceControl {
  bool ping_enabled = true;
  double ping_interval_s = 0.0;  ///< 0 = the device's own rate for the range (server/pipeline.hpp)
};

/// One alarm's state (IEC 61162-1 ALR): condition and acknowledgement, with when each changed.
struct AlarmState {
  bool active = false;
  bool acknowledged = false;
  double changed_t_s = 0.0;    ///< time of the last condition change (input clock)
  double last_sent_t_s = -1e300;  ///< wall time the ALR was last sent
};
inline constexpr int alarm_id_shallow = 1;     ///< ALR 001: depth below the alarm depth
inline constexpr int alarm_id_input_lost = 2;  ///< ALR 002: position input stale or missing
inline constexpr int alarm_id_chart_discrepancy = 3;  ///< ALR 003: real sounder and twin disagree (server/twin.hpp)
inline constexpr int alarm_id_deep = 4;        ///< ALR 004: depth beyond the deep-water alarm depth
inline constexpr int alarm_id_bottom_lost = 5; ///< ALR 005: no bottom in the last pings (core/sounder/device.hpp)

/// The engine hook: one ping from its input and the channel's settings. Null until the echo engine
/// is linked in (core/echo/engine.hpp); the pipeline then carries the chart sounding only.
using PingFn = std::function<core::Ping(const core::PingInput&, const core::ChannelSettings&, core::ShipRng&)>;

struct Hub;
/// Every own-ship of one daemon, in configuration order; ship 0 is the default of every API.
using Fleet = std::vector<Hub*>;

/// What one own-ship is and where it is: scene, chart, input and own-ship state, its place in the
/// daemon, the pipeline's per-ship state and its latest ping and sounding. Ingest and the pipeline
/// (server/pipeline.hpp) write it; everything else reads it.
struct ShipState {
  explicit ShipState(core::Scene s)
      : scene(std::move(s)), chart(core::make_chart_stack(scene)), tracker(scene.inputs), ingest(tracker),
        twin(TwinConfig{}, scene.transducer.draft_m, scene.ship.keel_draft_m) {
    ingest.set_real_depth_sink([this](const RealDepthReading& r) { twin.on_real(r); });
  }
  ShipState(const ShipState&) = delete;  // the ingest sink holds this object
  ShipState& operator=(const ShipState&) = delete;

  core::Scene scene;
  std::string scene_label;
  core::ChartStack chart;
  core::OwnShipTracker tracker;
  Ingest ingest;
  core::Sounding last_sounding;
  double started_t_s = 0.0;
  std::string ship_id = "0";         ///< config "ships"[i].id (default: the index)
  std::size_t ship_index = 0;
  std::uint64_t ping_number = 0;     ///< last ping number issued
  double last_ping_wall_s = -1e300;  ///< wall (or virtual) time of the last ping
  bool ping_in_flight = false;       ///< one ping per ship at a time runs on the engine pool
  core::ShipRng rng{0};
  core::BottomDetector detector;     ///< bottom tracking across the ship's pings (server/pipeline.hpp)
  std::uint64_t world_seed = 0;      ///< seeds the ship's world in its engine (echotwind --seed + ship index)
  PingFn ping_fn;                    ///< null: no engine linked (chart sounding only)
  std::shared_ptr<const core::Ping> last_ping;
  int hbt_sequence = 0;
  long long hbt_last_period = -1;    ///< HBT period index last sent
  /// The ship's own sounder beside the twin (config "ships"[i]."twin"; set_twin_config).
  TwinMonitor twin;
  /// The ping now running (or last run) fell in an input gap: no input for longer than the
  /// scene's inputs.gap_after_s. Its sounding is blank and the publishers flag it.
  bool ping_in_gap = false;
  std::uint64_t pings_without_bottom = 0;  ///< consecutive pings whose samples showed no bottom
  void set_twin_config(const TwinConfig& c) { twin = TwinMonitor(c, scene.transducer.draft_m, scene.ship.keel_draft_m); }
};

/// What the ship has done: the counters /metrics and /api/state show.
struct ShipCounters {
  OutputCounters out;
  std::uint64_t gap_pings = 0;      ///< pings that fell in an input gap
  std::uint64_t gaps = 0;           ///< input gaps begun
};

/// What the users and the instructor set, and the alarms they acknowledge: server/control.cpp,
/// server/faults.cpp and the bus write it.
struct ShipControl {
  DeviceControl control;
  /// Control access (DESIGN §6): clients of a server bound to a loopback address may always
  /// control; on any other address control needs this token (config "control_token"; empty = no
  /// remote control). Viewing never needs it. Shared by /ws, /api/settings and the echogram port.
  std::string control_token;
  /// Depth unit, deep-water and bottom-lost alarms, VRM, A-scope, picture advance, white line
  /// (core/sounder/device.hpp PanelSettings); /api/settings and the console read and set them.
  core::PanelSettings panel;
  AlarmState shallow_alarm;      ///< ALR 001
  AlarmState input_alarm;        ///< ALR 002
  AlarmState chart_alarm;        ///< ALR 003, from twin.discrepancy()
  AlarmState deep_alarm;         ///< ALR 004
  AlarmState bottom_lost_alarm;  ///< ALR 005
  std::vector<core::EventMark> event_marks;  ///< oldest first, at most core::event_marks_kept
  /// Interference rejection and clutter suppression (panel.interference_rejection, panel.clutter):
  /// the previous raw ping of each channel: moved into each ping's job, which draws the processed
  /// ping (report_ping), and back at finish_ping, which hands the listeners the processed ping.
  core::PictureProcessor picture;
  /// Instructor faults in force (server/faults.hpp; the bus and POST /api/faults).
  SounderFaults faults;
  /// The interferer an instructor switched off (server/bus "interference"), to switch it on again.
  std::optional<core::InterferenceConfig> interference_off;
};

/// Where the daemon's clock comes from (clock_now_s).
struct ShipPlayback {
  /// The daemon's playback, shared by every ship; null when the daemon runs live (wall clock).
  /// Borrowed: run_daemon owns it and destroys it only after its io loop has stopped.
  PlaybackControl* playback = nullptr;
};

/// The state of one own-ship. One daemon runs one Hub per ship (config "ships"); each has its own
/// input, transducer, chart, device, publishers and counters. The HTTP side holds ship 0's Hub and
/// reaches the others by find_ship(hub, "?ship=" value): an index ("0", "1") or a ship id.
/// The fields are grouped by concern in the bases (a function that needs one concern takes it:
/// clock_now_s takes the ShipPlayback); `hub.out`, `hub.control`, ... name them as before.
struct Hub : ShipState, ShipCounters, ShipControl, ShipPlayback {
  explicit Hub(core::Scene s) : ShipState(std::move(s)) {}

  /// Everything that publishes this ship's pings, settings and playback changes to its clients
  /// (echogram ports, consoles, the bus): registered once each (server/publisher.hpp).
  Publishers publishers;
  std::vector<PingListener> ping_listeners;          ///< closures, after the publishers (tests, tools)
  std::vector<SettingsListener> settings_listeners;  ///< closures, after the publishers (tests, tools)

  /// All ships of the daemon; null for a hub alone (tests, echotwin replay). Borrowed: run_daemon
  /// owns the Fleet and keeps it until its io loop has stopped.
  const Fleet* fleet = nullptr;
  /// The daemon's logbook (server/logbook.hpp), shared by every ship; null when none is
  /// configured. /api/logbook reads it. Borrowed: run_daemon owns it and outlives every Hub.
  class Logbook* logbook = nullptr;
  /// Fidelity from demand, deadlines (issue 16): server/demand.hpp.
  DemandState demand;
};

/// The daemon clock (s, UTC epoch) for everything that reads "now" outside the pipeline's own
/// schedule (HTTP, console, bus): the wall clock, or the playback's virtual clock.
double clock_now_s(const ShipPlayback& ship);

/// Tells the publishers of every ship of any's fleet (any alone without one) that the playback
/// changed (an accepted PlaybackControl::control). Call on the io_context thread.
void publish_playback(Hub& any);

/// The ship a "?ship=" value names: an index or a ship id; empty = ship 0 (the hub itself when it
/// has no fleet). nullptr when there is no such ship.
Hub* find_ship(Hub& any, std::string_view ship);

/// Prometheus text exposition (server/metrics.hpp) of one ship's counters, without a ship label
/// (/metrics?ship=).
std::string render_metrics(const Hub& hub, double now_s);
/// Every ship of the daemon in one exposition, each series with its `ship` label (/metrics).
std::string render_fleet_metrics(const Hub& any, double now_s);
/// echotwin_build_info and the process_* families, once per scrape.
std::string render_process_metrics();
/// The state, the latest sounding and the input counters as one JSON object.
std::string render_state_json(const Hub& hub, double now_s);
// The control interface shared by every client kind (console /ws and /api/settings, Ping-protocol
// set requests). Implemented in server/control.cpp.
/// The device settings as JSON (docs/operations.md "Control"):
///   writable: range_m (one of range_scales_m), shift_m (>= 0), gain (0..9), mode ("normal",
///   "zoom", "bottom_lock"), frequency ("low", "high", "dual"), alarm_depth_m (> 0), auto_range,
///   tvg (bool), ping_enabled (bool), ping_interval_ms (0 = the device's rate for the range,
///   else 50..60000), zoom_span_m (> 0);
///   panel (issue 20): depth_unit ("m", "ft", "fm"), deep_alarm (bool), deep_alarm_depth_m,
///   bottom_lost_alarm (bool), vrm (bool), vrm_depth_m, a_scope (bool), advance (pings per
///   column: 0 = stop, 1, 2, 4, 8, 16), white_line (bool), interference_rejection and clutter
///   (integers 0 = off ... 3, core/sounder/picture.hpp), transducer_draft_m and keel_draft_m
///   (0..30, the keel not above the transducer: the draft entry, applied to the scene);
///   read-only: range_scales_m, frequencies_hz, ping_interval_effective_ms, alarms
///   ({"shallow": {"active":, "acknowledged":}, "input_lost": {...}, "chart_discrepancy": {...},
///   "deep": {...}, "bottom_lost": {...}}), event_marks ([{"number", "t_s", "after_ping"}]), ship_id.
nlohmann::json settings_json(const Hub& hub);
/// Applies a partial settings object (the writable keys of settings_json, plus the actions
/// "acknowledge_alarms": true (every alarm) or an alarm's name, and "event_mark": true); all or nothing: one bad key refuses the whole patch with
/// "/key: reason"; unknown and read-only keys are refused. On success gives the new settings_json
/// to every publisher (Publisher::on_settings), then to the settings closures. Call on the io_context thread.
ControlOutcome apply_settings(Hub& hub, const nlohmann::json& patch);

/// The NMEA sentences for one sounding: DPT then DBT (talker SD).
std::string render_depth_sentences(const core::Sounding& s);
/// The logbook (SQLite, 12 h) is in server/logbook.hpp; the HTTP side's /api/logbook calls
/// Logbook::query and render_logbook_json / render_logbook_csv there.

}  // namespace echotwin::server
