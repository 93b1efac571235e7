#pragma once
// The daemon's shared state, owned by the io_context thread: scene, chart, own-ship state, the
// latest sounding and every counter. Sessions read it; only handlers on that thread touch it.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/chart/chart_stack.hpp"
#include "core/echo/ping.hpp"
#include "core/scene/scene.hpp"
#include "core/ship/own_ship.hpp"
#include "core/sounder/sounding.hpp"
#include "server/ingest.hpp"

namespace echotwin::server {

struct OutputCounters {
  std::uint64_t nmea_clients = 0;
  std::uint64_t nmea_clients_total = 0;
  std::uint64_t nmea_clients_dropped = 0;  ///< disconnected for not reading
  std::uint64_t nmea_sentences = 0;        ///< sentences put on the wire, summed over clients
  std::uint64_t nmea_bytes = 0;
  std::uint64_t soundings = 0;
  std::uint64_t http_requests = 0;
};

/// Called on the io_context thread for every ping after bottom detection: the echogram publishers
/// (Ping protocol TCP, /ws) encode it once and share the buffer among their clients.
using PingListener = std::function<void(const std::shared_ptr<const core::Ping>&, const core::Sounding&)>;
/// Called on the io_context thread after any accepted settings change (from any client), so every
/// console and Ping-protocol client can show it.
using SettingsListener = std::function<void(const nlohmann::json& settings)>;

/// The outcome of a control request: applied, or refused with a reason naming the key.
struct ControlOutcome {
  bool ok = false;
  std::string error;  ///< e.g. "/gain: 12 outside 0..9"; empty when ok
};

struct Hub {
  explicit Hub(core::Scene s) : scene(std::move(s)), chart(core::make_chart_stack(scene)), tracker(scene.inputs), ingest(tracker) {}

  core::Scene scene;
  std::string scene_label;
  core::ChartStack chart;
  core::OwnShipTracker tracker;
  Ingest ingest;
  core::Sounding last_sounding;
  OutputCounters out;
  double started_t_s = 0.0;
  std::vector<PingListener> ping_listeners;
  std::vector<SettingsListener> settings_listeners;
};

/// Prometheus text exposition of every counter.
std::string render_metrics(const Hub& hub, double now_s);
/// The state, the latest sounding and the input counters as one JSON object.
std::string render_state_json(const Hub& hub, double now_s);
// The control interface shared by every client kind (console /ws and /api/settings, Ping-protocol
// set requests). Implemented in server/control.cpp.
/// The device settings as JSON: range_m, shift_m, gain, mode, frequency, palette-independent keys.
nlohmann::json settings_json(const Hub& hub);
/// Applies a partial settings object (same keys as settings_json); all or nothing; on success
/// calls every settings listener.
ControlOutcome apply_settings(Hub& hub, const nlohmann::json& patch);

/// The NMEA sentences for one sounding: DPT then DBT (talker SD).
std::string render_depth_sentences(const core::Sounding& s);

}  // namespace echotwin::server
