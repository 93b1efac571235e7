#include "server/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/chart/chart_stack.hpp"
#include "core/echo/engine.hpp"
#include "core/echo/scene_echo.hpp"
#include "core/geo/local_frame.hpp"
#include "core/sounder/device.hpp"
#include "protocol/nmea/alr.hpp"
#include "protocol/nmea/dbt.hpp"
#include "protocol/nmea/dpt.hpp"
#include "protocol/nmea/hbt.hpp"

namespace echotwin::server {

namespace {
constexpr double kn_to_mps = 1852.0 / 3600.0;
// Time the device spends between receive windows (our choice, not from the FE-800 manual).
constexpr double processing_s = 0.05;
}  // namespace

double ping_interval_s(const Hub& hub) {
  if (hub.control.ping_interval_s > 0.0) return hub.control.ping_interval_s;
  const auto& d = hub.scene.device;
  const double c = d.sound_speed_mps > 0.0 ? d.sound_speed_mps : 1500.0;
  const double travel = 2.0 * (d.shift_m + d.range_m) / c + processing_s;
  const double fastest = d.max_ping_rate_hz > 0.0 ? 1.0 / d.max_ping_rate_hz : 0.5;
  return std::max(travel, fastest);
}

double schedule_phase(std::size_t ship_index) {
  // frac(i x (sqrt(5) - 1) / 2) in integer-exact steps: i x phi in double loses no more than
  // i x 1e-16, far below a microsecond of any period.
  constexpr double phi = 0.6180339887498949;
  const double x = static_cast<double>(ship_index) * phi;
  return x - std::floor(x);
}

double next_ping_due_s(const Hub& hub, double now_s, double after_s) {
  const double interval = ping_interval_s(hub);
  const double offset = schedule_phase(hub.ship_index) * interval;
  // 10 us: far above the rounding of k * interval at epoch magnitudes (~2.4e-7 s), far below a ping.
  constexpr double tol = 1e-5;
  const auto multiple_at_or_after = [&](double t) {
    return std::ceil((t - offset - tol) / interval) * interval + offset;
  };
  double lower = std::isfinite(after_s) ? after_s + 2.0 * tol : now_s;
  if (hub.last_ping_wall_s > -1e299) lower = std::max(lower, hub.last_ping_wall_s + interval);
  const double due = multiple_at_or_after(lower);
  const double newest = std::floor((now_s - offset + tol) / interval) * interval + offset;
  return newest - due > interval / 2 ? newest : due;
}

double output_period_s(const Hub& hub, const NmeaOutputConfig& config) {
  return config.interval_s > 0 ? config.interval_s : hub.scene.device.output_interval_s;
}

double next_output_due_s(const Hub& hub, double period_s, double after_s) {
  const double offset = schedule_phase(hub.ship_index) * period_s;
  constexpr double tol = 1e-5;  // as next_ping_due_s: a tick exactly at after_s is not taken again
  return (std::floor((after_s - offset + tol) / period_s) + 1.0) * period_s + offset;
}

core::ChannelSettings channel_settings(const Hub& hub) {
  const auto& d = hub.scene.device;
  const auto& f = hub.scene.transducer.frequencies_hz;
  const double frequency_hz = f.empty() ? 50000.0 : d.frequency_mode == core::FrequencyMode::high ? f.back() : f.front();
  // As the device model hands it to the engine (core/echo/scene_echo.hpp device_channel).
  return core::device_channel(hub.scene.echo, hub.scene.transducer, d, frequency_hz, ping_interval_s(hub));
}

std::optional<PingJob> begin_ping(Hub& hub, double now_s) {
  if (now_s - hub.last_ping_wall_s < ping_interval_s(hub) - 1e-6) return std::nullopt;
  if (!hub.control.ping_enabled) {
    // Keep the schedule, so pings resume on time when transmission is switched back on.
    hub.last_ping_wall_s = now_s;
    ++hub.out.pings_disabled;
    return std::nullopt;
  }
  if (hub.ping_in_flight) {
    ++hub.out.pings_skipped_busy;
    return std::nullopt;
  }
  hub.last_ping_wall_s = now_s;
  hub.ping_in_flight = true;
  // An input gap (issue 10): nothing received for longer than the scene's limit. The ping runs
  // (the echogram keeps its time axis) but blank and flagged; the last state is not carried over it.
  const auto heard = hub.tracker.last_receive_t_s();
  const bool gap = heard && now_s - *heard > hub.scene.inputs.gap_after_s;
  if (gap && !hub.ping_in_gap) ++hub.gaps;
  hub.ping_in_gap = gap;
  if (gap) ++hub.gap_pings;
  PingJob job;
  job.ship_index = hub.ship_index;
  job.wall_s = now_s;
  job.channel = channel_settings(hub);
  // What this ping computes: the scene's level, or the auto choice for the ship's consumers, less
  // any degradation (server/demand.hpp); null for the depth only.
  job.ping_fn = engine_for(hub, plan_ping(hub));
  job.rng = hub.rng;
  job.detector = hub.detector;
  job.alarm_depth_m = hub.scene.device.alarm_depth_m;
  job.in_gap = gap;
  job.faults = hub.faults;
  job.picture = std::move(hub.picture);  // handed back by finish_ping
  job.interference_rejection = hub.panel.interference_rejection;
  job.clutter = hub.panel.clutter;
  const double t = hub.tracker.input_time_of(now_s);  // ping time on the input clock (DESIGN §3)
  const auto st = hub.tracker.state_at(t);
  job.chart_sounding = core::sound(st, hub.chart, hub.scene, t);
  if (gap) {
    job.chart_sounding.depth_below_transducer_m.reset();
    job.chart_sounding.shallow_alarm = false;
    job.chart_sounding.no_depth = core::NoDepthReason::stale_position;
    job.chart_sounding.input_gap = true;
  }
  // The ping's input through the wiring every path shares (core/echo/scene_echo.hpp): the lever arm
  // under the attitude, the chart under the transducer while the position is fresh.
  core::ShipPose pose;
  if (st.position) {
    pose.reference = st.position->value;
    if (st.heading_deg) pose.heading_deg = st.heading_deg->value;
  }
  pose.roll_deg = st.roll_deg ? st.roll_deg->value : 0.0;
  pose.pitch_deg = st.pitch_deg ? st.pitch_deg->value : 0.0;
  pose.heave_m = st.heave_m ? st.heave_m->value : 0.0;
  pose.speed_mps = st.sog_kn ? st.sog_kn->value * kn_to_mps : 0.0;
  const bool fresh = st.position && job.chart_sounding.no_depth != core::NoDepthReason::stale_position && !gap;
  job.input = core::scene_ping_input(hub.scene, hub.chart, pose, t, fresh);
  job.input.ping_number = ++hub.ping_number;
  return job;
}

PingResult run_ping(PingJob job) {
  PingResult r;
  r.ship_index = job.ship_index;
  r.wall_s = job.wall_s;
  const auto t0 = std::chrono::steady_clock::now();
  core::Ping p;
  if (job.ping_fn) {
    p = job.ping_fn(job.input, job.channel, job.rng);
    r.samples = !p.samples_db.empty();
  } else {
    // No engine linked: the ping carries its metadata and no samples; depth is the chart's.
    p.settings = job.channel;
    p.range_start_m = job.channel.shift_m;
    p.range_step_m = 0.0;
    p.true_depth_below_transducer_m = job.chart_sounding.depth_below_transducer_m;
  }
  p.number = job.input.ping_number;
  p.t_s = job.input.t_s;
  p.transducer = job.input.transducer;
  p.roll_deg = job.input.roll_deg;
  p.pitch_deg = job.input.pitch_deg;
  p.heave_m = job.input.heave_m;
  // Detection produces the sounding from the samples; without samples the chart's answer stands.
  r.sounding = r.samples ? core::detected_sounding(job.chart_sounding, job.detector.update(p), job.alarm_depth_m)
                         : job.chart_sounding;
  // The seabed the echo was drawn from (the engine's table, Ping::sediment), not the chart's name:
  // what the state and the Ping-protocol stream report is what made the echo.
  if (r.samples) r.sounding.sediment = p.sediment;
  r.ping = std::make_shared<const core::Ping>(std::move(p));
  r.rng = job.rng;
  r.detector = std::move(job.detector);
  report_ping(job, r);
  r.engine_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

void report_ping(PingJob& job, PingResult& r) {
  if (job.in_gap) {
    r.sounding.depth_below_transducer_m.reset();
    r.sounding.shallow_alarm = false;
    r.sounding.input_gap = true;
  }
  // Instructor faults (server/faults.hpp) act on what the sounder reports, before anyone sees it;
  // the shallow alarm follows the reported depth, as the device compares its own reading.
  if (!job.faults.active().empty()) {
    const auto spikes = job.faults.spikes;
    apply_sounding_faults(job.faults, r.sounding, r.ping ? r.ping->number : job.input.ping_number);
    r.fault_spikes = job.faults.spikes - spikes;
    if (r.sounding.depth_below_transducer_m)
      r.sounding.shallow_alarm = *r.sounding.depth_below_transducer_m < job.alarm_depth_m;
  }
  // The picture (core/sounder/picture.hpp): detection ran on the raw samples (run_ping); every
  // display and echogram stream gets them as interference rejection and clutter suppression draw
  // them. The processor sees every ping, so a control switched on has its reference at once.
  if (r.ping && !r.ping->samples_db.empty()) {
    const auto& p = *r.ping;
    const int ir = job.interference_rejection, cl = job.clutter;
    if (ir > 0 || cl > 0) {
      auto shown = std::make_shared<core::Ping>(p);
      job.picture.apply(shown->samples_db, p.range_start_m, p.range_step_m, p.settings.frequency_hz, p.t_s, ir, cl);
      r.ping = std::move(shown);
    } else {
      job.picture.keep(p.samples_db, p.range_start_m, p.range_step_m, p.settings.frequency_hz, p.t_s);
    }
  }
  r.picture = std::move(job.picture);
}

void finish_ping(Hub& hub, PingResult r) {
  hub.ping_in_flight = false;
  // The gap, the faults and the picture are run_ping's (report_ping); their state comes back here.
  hub.faults.spikes += r.fault_spikes;
  hub.picture = std::move(r.picture);
  // Real versus twin: the twin's depth of this ping time, for the real sounder's of the same time.
  hub.twin.on_twin(r.ping ? r.ping->t_s : r.sounding.t_s, r.sounding.depth_below_surface_m());
  hub.rng = r.rng;
  hub.detector = std::move(r.detector);
  hub.last_sounding = r.sounding;
  hub.pings_without_bottom = r.sounding.no_bottom ? hub.pings_without_bottom + 1 : 0;
  hub.last_ping = r.ping;
  ++hub.out.pings;
  ++hub.out.soundings;
  hub.out.engine_seconds_total += r.engine_s;
  hub.out.engine_seconds_last = r.engine_s;
  hub.out.ping_duration.observe(r.engine_s);
  hub.publishers.ping(r.ping, r.sounding);
  for (auto& l : hub.ping_listeners) l(r.ping, r.sounding);
}

bool ping_now(Hub& hub, double now_s) {
  auto job = begin_ping(hub, now_s);
  if (!job) return false;
  finish_ping(hub, run_ping(std::move(*job)));
  return true;
}

std::string NmeaBatch::joined() const {
  std::string s;
  for (const auto& x : sentences) s += x;
  return s;
}

std::optional<double> input_age_s(const Hub& hub, double now_s) {
  const auto heard = hub.tracker.last_receive_t_s();
  if (!heard) return std::nullopt;
  return std::max(0.0, now_s - *heard);
}

core::Sounding current_sounding(const Hub& hub, double now_s) {
  core::Sounding s = hub.last_sounding;
  const bool never = hub.out.pings == 0;
  const bool old = now_s - hub.last_ping_wall_s > 3.0 * ping_interval_s(hub) + 0.5;
  if (never || old || !hub.control.ping_enabled) {
    // No ping, no depth: never repeat a stale number (DESIGN §5.3).
    s.depth_below_transducer_m.reset();
    s.shallow_alarm = false;
    if (s.no_depth == core::NoDepthReason::none) s.no_depth = core::NoDepthReason::stale_position;
  }
  return s;
}

namespace {

double time_of_day_s(double t_s) {
  const double d = std::fmod(t_s, 86400.0);
  return d < 0 ? d + 86400.0 : d;
}

/// Updates one alarm from its condition; returns the ALR to send now, if any.
std::optional<protocol::Alr> step_alarm(Hub& hub, AlarmState& a, bool condition, int id, const char* text,
                                        const NmeaOutputConfig& cfg, double now_s, double input_t_s) {
  bool send = false;
  if (condition != a.active) {
    a.active = condition;
    a.acknowledged = false;
    a.changed_t_s = input_t_s;
    if (condition) ++hub.out.alarms_raised;
    send = true;
  } else if (a.last_sent_t_s < -1e299) {
    send = a.active || a.changed_t_s != 0.0;  // an acknowledgement to announce
  } else if (a.active && !a.acknowledged && now_s - a.last_sent_t_s >= cfg.alr_repeat_s - 1e-6) {
    send = true;
  }
  if (!send) return std::nullopt;
  a.last_sent_t_s = now_s;
  protocol::Alr alr;
  alr.talker = cfg.talker;
  alr.utc_time_of_day_s = time_of_day_s(a.changed_t_s);
  alr.alarm_id = id;
  alr.active = a.active;
  alr.acknowledged = a.acknowledged;
  alr.text = text;
  return alr;
}

}  // namespace

NmeaBatch nmea_output(Hub& hub, const NmeaOutputConfig& cfg, double now_s) {
  NmeaBatch b;
  const auto s = current_sounding(hub, now_s);
  protocol::Dpt dpt;
  dpt.talker = cfg.talker;
  dpt.depth_below_transducer_m = s.depth_below_transducer_m;
  dpt.offset_m = s.dpt_offset_m();
  dpt.range_m = s.range_m;
  for (const auto& kind : cfg.sentences) {
    if (kind == "DPT") b.sentences.push_back(protocol::format_dpt(dpt));
    else if (kind == "DBT") b.sentences.push_back(protocol::format_depth_units(cfg.talker, "DBT", s.depth_below_transducer_m));
    else if (kind == "DBS") b.sentences.push_back(protocol::format_depth_units(cfg.talker, "DBS", s.depth_below_surface_m()));
    else if (kind == "DBK") b.sentences.push_back(protocol::format_depth_units(cfg.talker, "DBK", s.depth_below_keel_m()));
  }
  const double input_t = hub.tracker.input_time_of(now_s);
  // Input loss: no position, or a stale one, once the start-up grace (one input timeout) is over.
  const bool lost = (s.no_depth == core::NoDepthReason::stale_position ||
                     s.no_depth == core::NoDepthReason::no_position) &&
                    now_s - hub.started_t_s > hub.scene.device.input_timeout_s && hub.control.ping_enabled;
  const auto shallow = step_alarm(hub, hub.shallow_alarm, s.shallow_alarm, alarm_id_shallow, "SHALLOW DEPTH", cfg,
                                  now_s, input_t);
  const auto input = step_alarm(hub, hub.input_alarm, lost, alarm_id_input_lost, "POSITION INPUT LOST", cfg, now_s,
                                input_t);
  const auto chart = step_alarm(hub, hub.chart_alarm, hub.twin.discrepancy(), alarm_id_chart_discrepancy,
                                "CHART DISCREPANCY", cfg, now_s, input_t);
  // The panel's deep-water and bottom-lost alarms (core/sounder/device.hpp), when switched on.
  const bool fresh = s.no_depth != core::NoDepthReason::stale_position;
  const auto deep = step_alarm(hub, hub.deep_alarm,
                               hub.panel.deep_alarm && core::deep_alarm_condition(hub.deep_alarm.active, s.depth_below_transducer_m,
                                                                                   hub.panel.deep_alarm_depth_m),
                               alarm_id_deep, "DEEP WATER", cfg, now_s, input_t);
  const auto bottom = step_alarm(hub, hub.bottom_lost_alarm,
                                 hub.panel.bottom_lost_alarm && fresh && core::bottom_lost_condition(hub.pings_without_bottom),
                                 alarm_id_bottom_lost, "BOTTOM LOST", cfg, now_s, input_t);
  if (cfg.alr) {
    if (shallow) b.sentences.push_back(protocol::format_alr(*shallow));
    if (input) b.sentences.push_back(protocol::format_alr(*input));
    if (chart) b.sentences.push_back(protocol::format_alr(*chart));
    if (deep) b.sentences.push_back(protocol::format_alr(*deep));
    if (bottom) b.sentences.push_back(protocol::format_alr(*bottom));
  }
  if (cfg.hbt_interval_s > 0.0) {
    const auto k = static_cast<long long>(std::floor((now_s - hub.started_t_s) / cfg.hbt_interval_s + 1e-9));
    if (k != hub.hbt_last_period) {
      hub.hbt_last_period = k;
      protocol::Hbt h;
      h.talker = cfg.talker;
      h.interval_s = cfg.hbt_interval_s;
      h.normal = !hub.input_alarm.active;
      h.sequence = hub.hbt_sequence;
      hub.hbt_sequence = (hub.hbt_sequence + 1) % 10;
      b.sentences.push_back(protocol::format_hbt(h));
    }
  }
  return b;
}

LogbookRow logbook_row(const Hub& hub, double now_s) {
  const auto s = current_sounding(hub, now_s);
  LogbookRow r;
  // Keyed by the daemon's clock (wall, or replay's virtual one): the input clock is re-estimated
  // with every timed sentence and may step by a second, which would skip or repeat rows.
  r.t_s = std::floor(now_s);
  r.ship_id = hub.ship_id;
  if (s.position) {
    r.lat_deg = s.position->lat_deg;
    r.lon_deg = s.position->lon_deg;
  }
  r.depth_below_transducer_m = s.depth_below_transducer_m;
  r.depth_below_surface_m = s.depth_below_surface_m();
  r.depth_below_keel_m = s.depth_below_keel_m();
  r.range_m = s.range_m;
  r.shallow_alarm = hub.shallow_alarm.active;
  r.input_alarm = hub.input_alarm.active;
  r.ping_number = hub.ping_number;
  const double input_t = hub.tracker.input_time_of(now_s);
  if (const auto& p = hub.twin.last_pair(); p && input_t - p->t_s <= hub.twin.config().stale_after_s) {
    r.real_depth_below_surface_m = p->real_depth_below_surface_m;
    r.twin_residual_m = p->residual_m;
  }
  r.chart_alarm = hub.chart_alarm.active;
  r.input_age_s = input_age_s(hub, now_s);
  r.input_gap = r.input_age_s && *r.input_age_s > hub.scene.inputs.gap_after_s;
  for (const auto& m : hub.event_marks)
    if (core::event_mark_in_row(m, r.t_s)) r.event_mark = m.number;
  r.faults = hub.faults.active();
  r.deep_alarm = hub.deep_alarm.active;
  r.bottom_lost_alarm = hub.bottom_lost_alarm.active;
  return r;
}

PingFn engine_ping_fn(const Hub& hub) {
  // The scene's charts (sediments, point targets) through the wiring render and tradeoff share.
  auto engine = std::make_shared<const core::EchoEngine>(
      core::make_scene_engine(hub.scene.echo, hub.chart, {channel_settings(hub)}, hub.world_seed));
  return [engine](const core::PingInput& in, const core::ChannelSettings& ch, core::ShipRng& rng) {
    return engine->ping(in, ch, rng);
  };
}

}  // namespace echotwin::server
