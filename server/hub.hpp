#pragma once
// The daemon's shared state, owned by the io_context thread: scene, chart, own-ship state, the
// latest sounding and every counter. Sessions read it; only handlers on that thread touch it.

#include <cstdint>
#include <string>

#include "core/chart/chart_stack.hpp"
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
};

/// Prometheus text exposition of every counter.
std::string render_metrics(const Hub& hub, double now_s);
/// The state, the latest sounding and the input counters as one JSON object.
std::string render_state_json(const Hub& hub, double now_s);
/// The NMEA sentences for one sounding: DPT then DBT (talker SD).
std::string render_depth_sentences(const core::Sounding& s);

}  // namespace echotwin::server
