#include "server/demand.hpp"
#include "server/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "server/hub.hpp"
#include "server/pipeline.hpp"

namespace echotwin::server {

std::string_view echo_level_name(EchoLevel level) {
  switch (level) {
    case EchoLevel::depth_only: return "depth_only";
    case EchoLevel::l0: return "L0";
    case EchoLevel::l1: return "L1";
    case EchoLevel::l2: return "L2";
    case EchoLevel::l3: return "L3";
  }
  return "?";
}

EchoLevel echo_level_of(core::Fidelity f) {
  switch (f) {
    case core::Fidelity::l0: return EchoLevel::l0;
    case core::Fidelity::l1: return EchoLevel::l1;
    case core::Fidelity::l2: return EchoLevel::l2;
    case core::Fidelity::l3: return EchoLevel::l3;
  }
  return EchoLevel::l1;
}

namespace {

core::Fidelity fidelity_of(EchoLevel l) {
  switch (l) {
    case EchoLevel::l0: return core::Fidelity::l0;
    case EchoLevel::l2: return core::Fidelity::l2;
    case EchoLevel::l3: return core::Fidelity::l3;
    default: return core::Fidelity::l1;
  }
}

/// The scene's echo with the level set and, without clutter, the echoes that are not the seabed's
/// or the water's own left out: volume layers, fish, bubbles, interference. Speckle (L2's texture
/// of the seabed echo) and the chart's point targets stay.
core::EchoConfig echo_for(const core::EchoConfig& scene, EchoLevel level, bool clutter) {
  core::EchoConfig c = scene;
  c.fidelity = fidelity_of(level);
  if (!clutter) {
    c.phenomena.layers.clear();
    c.phenomena.fish.reset();
    c.phenomena.bubbles.reset();
    c.phenomena.interference.reset();
  }
  return c;
}

bool has_clutter(const core::EchoConfig& c) {
  const auto& p = c.phenomena;
  return !p.layers.empty() || p.fish || p.bubbles || p.interference;
}

std::string budget_text(const core::AccuracyBudget& b, bool consumer) {
  char t[128];
  if (consumer)
    std::snprintf(t, sizeof t, "depth within %.3g m and echo level within %.3g dB of L3", b.depth_error_m,
                  b.echo_level_error_db);
  else
    std::snprintf(t, sizeof t, "depth within %.3g m of L3", b.depth_error_m);
  return t;
}

PingPlan plan_for(const Hub& hub, bool consumer, int step) {
  PingPlan p;
  if (hub.scene.fidelity_auto) {
    const auto c = choose_level(*hub.scene.fidelity_auto, consumer);
    p.level = c.level;
    p.reason = c.reason;
  } else {
    p.level = echo_level_of(hub.scene.echo.fidelity);
    p.reason = "the scene's fidelity";
  }
  const EchoLevel wanted = p.level;
  if (step >= static_cast<int>(DegradeStep::unwatched_depth_only) && !consumer && p.level != EchoLevel::depth_only) {
    p.level = EchoLevel::depth_only;
    p.reason += "; degraded (deadline misses): nobody watches, depth only";
  }
  if (step >= static_cast<int>(DegradeStep::clutter_off) && p.level != EchoLevel::depth_only &&
      has_clutter(hub.scene.echo)) {
    p.clutter = false;
    p.reason += "; degraded (deadline misses): clutter off";
  }
  if (step >= static_cast<int>(DegradeStep::level_down_1) && p.level > EchoLevel::l1) {
    const int down = std::min(step - static_cast<int>(DegradeStep::clutter_off), 2);
    p.level = static_cast<EchoLevel>(std::max(static_cast<int>(EchoLevel::l1), static_cast<int>(p.level) - down));
    p.reason += "; degraded (deadline misses): level lowered";
  }
  if (step >= static_cast<int>(DegradeStep::depth_only_all) && p.level != EchoLevel::depth_only) {
    p.level = EchoLevel::depth_only;
    p.reason += "; degraded (deadline misses): depth only on every ship";
  }
  p.degraded = p.level != wanted || !p.clutter;
  return p;
}

PingFn engine_of(Hub& hub, const PingPlan& plan) {
  // No engine linked (tests, a build without the echo engine): the chart sounding, as before.
  if (!hub.ping_fn || plan.level == EchoLevel::depth_only) return nullptr;
  const core::EchoConfig want = echo_for(hub.scene.echo, plan.level, plan.clutter);
  if (want == hub.scene.echo) return hub.ping_fn;
  auto& kept = hub.demand.engines;
  for (const auto& [cfg, fn] : kept)
    if (cfg == want) return fn;
  // engine_ping_fn builds for hub.scene.echo: give it the wanted echo for the call, then put the
  // scene's back (as the bus adapter relinks an engine, server/bus/adapter.cpp).
  const core::EchoConfig scene_echo = hub.scene.echo;
  hub.scene.echo = want;
  PingFn fn = engine_ping_fn(hub);
  hub.scene.echo = scene_echo;
  ++hub.demand.engines_built;
  kept.emplace_back(want, fn);
  return fn;
}

}  // namespace

const std::vector<LevelCost>& level_table() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  // docs/performance.md "Trade-off table", 17 Dec 2026, re-measured against the new L3 (its
  // coherent complex-envelope sum; docs/model.md "L3's envelope and its speckle") by
  //   echotwin tradeoff --pings 400
  // on the embedded default scene (the demo's L2 scene, its own 30 deg channel): pings/s on one
  // core (wall-clock under load; only their order matters here, which held unloaded too), depth
  // error = |detection bias vs L3|, echo level error = envelope RMS vs L3. Re-run on the same
  // tree 17 Dec: errors identical (fixed seed). depth_only is not in that table: its cost is one
  // chart look-up (docs/performance.md "Charts": 148 ns for a full sample of the corridor grid, so
  // about 10^6 per second is an understatement), and its depth is the chart's, L3's bias against
  // the truth away from L3 (3.7 cm). L0 draws an image, not dB: its echo level is not comparable.
  static const std::vector<LevelCost> t{
      {EchoLevel::depth_only, 1.0e6, 0.037, inf},
      {EchoLevel::l0, 864943.0, 0.047, inf},
      {EchoLevel::l1, 4106.0, 0.027, 0.34},
      {EchoLevel::l2, 1367.0, 0.014, 0.31},
      {EchoLevel::l3, 53.0, 0.0, 0.0},
  };
  return t;
}

LevelChoice choose_level(const core::AccuracyBudget& budget, bool consumer) {
  const std::string who = consumer ? "auto, echogram watched: " : "auto, nobody watches the echogram: ";
  for (const auto& row : level_table()) {
    if (consumer && row.level == EchoLevel::depth_only) continue;
    if (row.depth_error_m > budget.depth_error_m + 1e-12) continue;
    if (consumer && !(row.echo_level_error_db <= budget.echo_level_error_db + 1e-12)) continue;
    return {row.level, who + "the cheapest level with " + budget_text(budget, consumer)};
  }
  return {EchoLevel::l3, who + "no level has " + budget_text(budget, consumer) + "; L3, the reference"};
}

std::string_view degrade_step_name(int step) {
  switch (step) {
    case 0: return "none";
    case 1: return "unwatched_depth_only";
    case 2: return "clutter_off";
    case 3: return "level_down_1";
    case 4: return "level_down_2";
    case 5: return "depth_only_all";
  }
  return "?";
}

double output_deadline_s(double period_s) { return 0.1 * period_s; }

bool has_echogram_consumer(const Hub& hub) {
  return hub.out.echogram_clients + hub.demand.console_clients + hub.demand.fixed_consumers > 0;
}

PingPlan plan_ping(const Hub& hub) { return plan_for(hub, has_echogram_consumer(hub), hub.demand.degrade_step); }

PingFn engine_for(Hub& hub, const PingPlan& plan) {
  auto& d = hub.demand;
  const bool first = d.reason == "no ping yet";
  if (!first && (plan.level != d.level || plan.clutter != d.clutter)) ++d.level_changes;
  d.level = plan.level;
  d.clutter = plan.clutter;
  d.reason = plan.reason;
  ++d.pings_by_level[static_cast<int>(plan.level)];
  if (plan.degraded) ++d.degraded_pings;
  return engine_of(hub, plan);
}

void write_demand_metrics(MetricsText& m, const Hub& hub, const std::string& ship) {
  const auto& d = hub.demand;
  auto head = [&](const char* name, const char* type, const char* text) { m.family(name, type, text); };
  auto line = [&](const char* name, const std::string& labels, double v) {
    m.sample(name, join_labels(ship, labels), v);
  };
  head("echotwin_fidelity_level", "gauge", "1 for the level the ship's last ping ran (depth_only: no samples), with why.");
  for (const auto& row : level_table())
    line("echotwin_fidelity_level",
         "level=\"" + std::string(echo_level_name(row.level)) + "\"" +
             (row.level == d.level ? ",reason=\"" + d.reason + "\"" : std::string()),
         row.level == d.level ? 1 : 0);
  head("echotwin_fidelity_auto", "gauge", "1 when the scene says \"fidelity\": \"auto\".");
  line("echotwin_fidelity_auto", "", hub.scene.fidelity_auto ? 1 : 0);
  head("echotwin_fidelity_clutter", "gauge", "1 while the ship's pings draw the scene's clutter (layers, fish, bubbles, interference).");
  line("echotwin_fidelity_clutter", "", d.clutter ? 1 : 0);
  head("echotwin_echogram_consumers", "gauge", "Consumers of the ship's echogram, by kind.");
  line("echotwin_echogram_consumers", "kind=\"echogram\"", static_cast<double>(hub.out.echogram_clients));
  line("echotwin_echogram_consumers", "kind=\"console\"", static_cast<double>(d.console_clients));
  line("echotwin_echogram_consumers", "kind=\"fixed\"", static_cast<double>(d.fixed_consumers));
  head("echotwin_pings_by_level_total", "counter", "Pings run, by what they computed.");
  for (const auto& row : level_table())
    line("echotwin_pings_by_level_total", "level=\"" + std::string(echo_level_name(row.level)) + "\"",
         static_cast<double>(d.pings_by_level[static_cast<int>(row.level)]));
  head("echotwin_fidelity_level_changes_total", "counter", "Pings that ran another level or clutter than the ping before.");
  line("echotwin_fidelity_level_changes_total", "", static_cast<double>(d.level_changes));
  head("echotwin_degrade_step", "gauge", "The daemon's degradation step (0 none .. 5 depth only on every ship).");
  line("echotwin_degrade_step", "", d.degrade_step);
  head("echotwin_degradations_total", "counter", "Times the daemon's degradation step rose while this ship ran.");
  line("echotwin_degradations_total", "", static_cast<double>(d.degradations));
  head("echotwin_recoveries_total", "counter", "Times the daemon's degradation step came down again while this ship ran.");
  line("echotwin_recoveries_total", "", static_cast<double>(d.recoveries));
  head("echotwin_degraded_pings_total", "counter", "Pings that computed less than they would without degradation.");
  line("echotwin_degraded_pings_total", "", static_cast<double>(d.degraded_pings));
  head("echotwin_ping_deadline_misses_total", "counter", "Ping times whose ping was not back by the next ping time (or never ran).");
  line("echotwin_ping_deadline_misses_total", "", static_cast<double>(d.ping_deadline_misses));
  head("echotwin_output_ticks_total", "counter", "NMEA output ticks run.");
  line("echotwin_output_ticks_total", "", static_cast<double>(d.output_ticks));
  head("echotwin_output_deadline_misses_total", "counter", "NMEA output ticks handed to the sockets more than a tenth of the period late.");
  line("echotwin_output_deadline_misses_total", "", static_cast<double>(d.output_deadline_misses));
  head("echotwin_output_late_seconds", "gauge", "How late the ship's NMEA output ticks were handed to the sockets, by which.");
  line("echotwin_output_late_seconds", "which=\"last\"", d.output_late_last_s);
  line("echotwin_output_late_seconds", "which=\"max\"", d.output_late_max_s);
}

nlohmann::json demand_json(const Hub& hub) {
  const auto& d = hub.demand;
  nlohmann::json j;
  j["mode"] = hub.scene.fidelity_auto ? "auto" : "fixed";
  j["scene_level"] = std::string(core::fidelity_name(hub.scene.echo.fidelity));
  j["level"] = std::string(echo_level_name(d.level));
  j["clutter"] = d.clutter;
  j["reason"] = d.reason;
  if (hub.scene.fidelity_auto)
    j["accuracy"] = {{"depth_error_m", hub.scene.fidelity_auto->depth_error_m},
                     {"echo_level_error_db", hub.scene.fidelity_auto->echo_level_error_db}};
  else
    j["accuracy"] = nullptr;
  j["consumers"] = {{"echogram", hub.out.echogram_clients}, {"console", d.console_clients}, {"fixed", d.fixed_consumers}};
  nlohmann::json by = nlohmann::json::object();
  for (const auto& row : level_table()) by[std::string(echo_level_name(row.level))] = d.pings_by_level[static_cast<int>(row.level)];
  j["pings_by_level"] = by;
  j["level_changes"] = d.level_changes;
  j["degrade_step"] = d.degrade_step;
  j["degrade_step_name"] = std::string(degrade_step_name(d.degrade_step));
  j["degradations"] = d.degradations;
  j["recoveries"] = d.recoveries;
  j["degraded_pings"] = d.degraded_pings;
  j["deadlines"] = {{"ping_misses", d.ping_deadline_misses},
                    {"output_ticks", d.output_ticks},
                    {"output_misses", d.output_deadline_misses},
                    {"output_late_last_s", d.output_late_last_s},
                    {"output_late_max_s", d.output_late_max_s}};
  j["engines_built"] = d.engines_built;
  return j;
}

void build_engines(Hub& hub) {
  for (const bool consumer : {true, false})
    for (int step = 0; step <= degrade_step_max; ++step) engine_of(hub, plan_for(hub, consumer, step));
}

}  // namespace echotwin::server
