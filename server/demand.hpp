#pragma once
// What each ship's pings compute, and whether they are on time (docs/performance.md "Fidelity from
// demand" and "Deadlines under load"; docs/scene.md "fidelity": "auto").
//
// A ping's work is chosen at begin_ping (server/pipeline.cpp) from three things:
//  - the scene: a fixed level ("fidelity": "L1") or "auto" with an accuracy budget;
//  - the ship's echogram consumers: Ping-protocol clients, /ws consoles, the DDS bus, a replay's
//    frame sink. Without one nobody reads the samples, and an auto ship computes the depth only;
//  - the daemon's degradation step (DegradeStep), raised when pings or output ticks miss their
//    deadlines and lowered again when they stop missing.
// Engines for other levels than the scene's are built once and kept (engine_for), through
// engine_ping_fn (server/pipeline.hpp) with the level set in a copy of the scene's echo.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/echo/echo_config.hpp"
#include "core/echo/ping.hpp"
#include "core/scene/scene.hpp"

namespace echotwin::server {

struct Hub;
/// As server/hub.hpp declares it (the engine hook).
using PingFn = std::function<core::Ping(const core::PingInput&, const core::ChannelSettings&, core::ShipRng&)>;

/// What a ping computes: the chart's depth at the transducer and nothing else, or an engine level
/// (samples, detection, and the phenomena of the level).
enum class EchoLevel { depth_only, l0, l1, l2, l3 };
std::string_view echo_level_name(EchoLevel level);
EchoLevel echo_level_of(core::Fidelity f);

/// One row of the table the daemon chooses from: docs/performance.md "Trade-off table"
/// (`echotwin tradeoff --pings 200` on the embedded default scene, 13 Dec 2026); errors against L3.
struct LevelCost {
  EchoLevel level;
  double pings_per_s;          ///< on one core
  double depth_error_m;        ///< |detection bias against L3|; depth_only: L3's bias against the truth
  double echo_level_error_db;  ///< envelope RMS against L3; +inf: no comparable samples
};
/// Cheapest first.
const std::vector<LevelCost>& level_table();

/// The cheapest level of level_table within the budget, and why. With no echogram consumer the
/// echo-level limit does not apply (nobody sees the samples) and depth_only is a candidate; with
/// one, only levels that draw an echogram are. L3 when nothing else meets it (it is the reference).
struct LevelChoice {
  EchoLevel level = EchoLevel::l1;
  std::string reason;
};
LevelChoice choose_level(const core::AccuracyBudget& budget, bool consumer);

/// The degradation policy (docs/performance.md "Deadlines under load"), in the order it is applied;
/// each step keeps the ones before it.
enum class DegradeStep : int {
  none = 0,
  unwatched_depth_only = 1,  ///< ships nobody watches compute the depth only
  clutter_off = 2,           ///< the rest drop layers, fish, bubbles and interference
  level_down_1 = 3,          ///< ... and run one level lower (not below L1)
  level_down_2 = 4,          ///< ... two levels lower (not below L1)
  depth_only_all = 5,        ///< every ship computes the depth only
};
inline constexpr int degrade_step_max = 5;
std::string_view degrade_step_name(int step);

/// The deadlines (docs/performance.md "Deadlines under load"):
///  - a ping due at D must be back from the engine (finish_ping) by D + its ping interval, the
///    instant the next one is due; a ping time that finds the previous ping still running, or
///    that a starved timer passed over, is a miss too;
///  - an output tick due at T must be handed to the sockets by T + output_deadline_s(period).
/// A tenth of the output period (0.1 s at the FE-800's 1 Hz): our choice, so that a tick can never
/// be taken for its neighbour and a listener's 1 Hz time base stays within a tenth of a period.
double output_deadline_s(double period_s);

/// Per ship, in the Hub (block "issue 16"); touched on the io thread only.
struct DemandState {
  // Consumers of the echogram besides the Ping-protocol clients (hub.out.echogram_clients).
  std::uint64_t console_clients = 0;  ///< /ws consoles of this ship (server/ws_console.cpp)
  std::uint64_t fixed_consumers = 0;  ///< consumers for the whole run: the DDS bus, a replay's frame sink

  // What the last ping ran, and why (for /api/state and /metrics).
  EchoLevel level = EchoLevel::l1;
  bool clutter = true;
  std::string reason = "no ping yet";
  std::uint64_t level_changes = 0;  ///< pings that ran another level or clutter than the one before
  std::uint64_t pings_by_level[5] = {0, 0, 0, 0, 0};  ///< indexed by EchoLevel
  std::uint64_t degraded_pings = 0;  ///< pings that ran less than they would without degradation

  // Deadlines.
  int degrade_step = 0;              ///< the daemon's step, copied to every ship (server/daemon.cpp)
  std::uint64_t degradations = 0;    ///< times the daemon's step rose while this ship ran
  std::uint64_t recoveries = 0;      ///< times it came down again
  std::uint64_t ping_deadline_misses = 0;
  std::uint64_t output_ticks = 0;
  std::uint64_t output_deadline_misses = 0;
  double output_late_last_s = 0.0;   ///< handed to the sockets this long after its due instant
  double output_late_max_s = 0.0;
  double ping_due_s = 0.0;           ///< the ping in flight: its due instant and deadline
  double ping_deadline_s = 0.0;

  /// Engines built for other levels and clutter than the scene's (engine_for).
  std::vector<std::pair<core::EchoConfig, PingFn>> engines;
  std::uint64_t engines_built = 0;
};

/// Has the ship an echogram consumer now.
bool has_echogram_consumer(const Hub& hub);

/// What the next ping of the ship computes (level, clutter, why): the scene's level or the auto
/// choice, lowered by the degradation step.
struct PingPlan {
  EchoLevel level = EchoLevel::l1;
  bool clutter = true;
  bool degraded = false;
  std::string reason;
};
PingPlan plan_ping(const Hub& hub);

/// The PingFn for a plan: null for depth_only; hub.ping_fn for the scene's own echo (as the daemon,
/// a replay or the bus set it); else a kept engine, built on first use (build_engines builds
/// them ahead). Records the plan in hub.demand.
PingFn engine_for(Hub& hub, const PingPlan& plan);
/// Builds ahead every engine plan_ping may ask for (the auto choices and the degradation steps),
/// so that no engine is built on the io thread while the daemon runs.
void build_engines(Hub& hub);

class MetricsText;
/// /metrics families: echotwin_fidelity_level{level=...} 1, the consumers, the pings by level, the
/// degradation step and the deadline counters (docs/operations.md lists them); `ship` is the ship
/// label (`ship="ID"`) or "" for a one-ship scrape, as write_ship_metrics takes it.
void write_demand_metrics(MetricsText& m, const Hub& hub, const std::string& ship);
/// /api/state "fidelity": mode, level, clutter, reason, budget, consumers, degrade step and the
/// deadline counters.
nlohmann::json demand_json(const Hub& hub);

}  // namespace echotwin::server
