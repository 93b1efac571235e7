#include "server/bus/adapter.hpp"

#include "server/bus/auth.hpp"

#include <algorithm>
#include <cmath>

#include <boost/asio/post.hpp>
#include <spdlog/spdlog.h>

#include "core/scene/echo_config.hpp"
#include "core/scene/json_reader.hpp"
#include "server/net.hpp"
#include "server/pipeline.hpp"

namespace echotwin::server::bus {

namespace b = echotwin::bus;

namespace {

const char* no_depth_name(core::NoDepthReason r) {
  switch (r) {
    case core::NoDepthReason::none: return "";
    case core::NoDepthReason::no_position: return "no_position";
    case core::NoDepthReason::stale_position: return "stale_position";
    case core::NoDepthReason::no_chart_data: return "no_chart_data";
    case core::NoDepthReason::too_shallow: return "too_shallow";
    case core::NoDepthReason::no_bottom: return "no_bottom";
  }
  return "unknown";
}

double or_nan(const std::optional<double>& v) { return v ? *v : b::not_given; }

bool finite(double v) { return std::isfinite(v); }

/// One own-ship state from the bus as estimator observations. The estimator takes at most
/// SentenceObservations::capacity quantities per call, so motion and attitude go as two "sentences"
/// with the same time.
void feed_tracker(core::OwnShipTracker& tracker, const echotwin_bus_OwnShipState& s, double receive_t_s) {
  core::SentenceObservations motion, attitude;
  if (finite(s.t_s)) motion.time.epoch_s = attitude.time.epoch_s = s.t_s;
  if (finite(s.lat_deg) && finite(s.lon_deg) && std::abs(s.lat_deg) <= 90.0 && std::abs(s.lon_deg) <= 180.0)
    motion.add_position(core::GeoPoint{s.lat_deg, s.lon_deg});
  auto add = [](core::SentenceObservations& o, core::Quantity q, double v, double lo, double hi) {
    if (finite(v) && v >= lo && v <= hi) o.add(q, v);
  };
  add(motion, core::Quantity::heading, s.heading_deg, 0.0, 360.0);
  add(motion, core::Quantity::sog, s.sog_kn, 0.0, 100.0);
  add(motion, core::Quantity::cog, s.cog_deg, 0.0, 360.0);
  add(motion, core::Quantity::rot, s.rot_deg_per_min, -1000.0, 1000.0);
  add(motion, core::Quantity::stw, s.stw_kn, -100.0, 100.0);
  add(attitude, core::Quantity::roll, s.roll_deg, -90.0, 90.0);
  add(attitude, core::Quantity::pitch, s.pitch_deg, -90.0, 90.0);
  add(attitude, core::Quantity::heave, s.heave_m, -50.0, 50.0);
  // The scene's inputs.sources rules match a bus source by sender "dds", tag_source = source_id,
  // talker "DDS", sentence "OwnShipState" (docs/protocol.md "DDS bus").
  const core::SourceInfo src{"dds", s.source_id ? std::string_view(s.source_id) : std::string_view{}, "DDS",
                             "OwnShipState"};
  if (motion.count > 0) tracker.observe(motion, src, receive_t_s);
  if (attitude.count > 0) tracker.observe(attitude, src, receive_t_s);
}

}  // namespace

EchogramBytes echogram_bytes(const std::vector<float>& samples_db) {
  EchogramBytes e;
  if (samples_db.empty()) return e;
  const auto [lo, hi] = std::minmax_element(samples_db.begin(), samples_db.end());
  e.min_db = *lo;
  e.max_db = *hi;
  const float span = e.max_db > e.min_db ? e.max_db - e.min_db : 1.0f;
  e.samples.reserve(samples_db.size());
  for (float v : samples_db)
    e.samples.push_back(static_cast<std::uint8_t>(std::clamp(std::lround(255.0f * (v - e.min_db) / span), 0L, 255L)));
  return e;
}

CommandOutcome apply_instructor_command(Hub& hub, const std::string& command, const nlohmann::json& args) {
  CommandOutcome out;
  auto refuse = [&](std::string why) {
    out.ok = false;
    out.error = std::move(why);
    return out;
  };
  if (!args.is_object()) return refuse("args must be a JSON object");
  if (command == "settings") {
    const auto r = apply_settings(hub, args);
    out.ok = r.ok;
    out.error = r.error;
    return out;
  }
  if (command != "scene") {
    // Faults: one implementation for the bus and POST /api/faults (server/faults.hpp).
    const auto f = apply_fault(hub, command, args);
    out.ok = f.ok;
    out.error = f.error;
    out.note = f.note;
    return out;
  }
  {  // "scene": the echo part of the ship's scene, live: "fidelity", "water" and "phenomena" as in a scene
    // file (docs/scene.md), parsed by the same reader, all or nothing. Keys not given keep their
    // defaults, as in a scene file. Charts, transducer, ship and route need a restart.
    if (!args.contains("scene") || !args["scene"].is_object()) return refuse("/scene: must be a JSON object");
    for (const auto& [key, value] : args["scene"].items())
      if (key != "fidelity" && key != "water" && key != "phenomena")
        return refuse("/scene/" + key + ": not changeable while running (fidelity, water, phenomena are)");
    if (!hub.ping_fn) return refuse("no echo engine linked to this ship");
    core::EchoConfig echo;
    try {
      core::JsonReader r(args["scene"], "instructor command", "/scene");
      echo = core::parse_echo_config(r);
    } catch (const core::SceneError& e) {
      return refuse(e.pointer() + ": " + e.reason());
    }
    hub.scene.echo = echo;
    hub.interference_off.reset();
    // Pings already on the engine pool keep the engine their job copied; the next one gets this.
    hub.ping_fn = engine_ping_fn(hub);
    out.ok = true;
    out.note = "echo engine relinked at fidelity ";
    out.note += fidelity_name(echo.fidelity);
    return out;
  }
}

BusAdapter::BusAdapter(boost::asio::io_context& io, const Fleet& fleet, const BusOptions& options)
    : io_(io), options_(options), alive_(std::make_shared<bool>(true)) {
  participant_ = std::make_unique<b::Participant>(options.bus);
  using b::Topic;
  sounding_writer_ = participant_->writer(Topic::sounding);
  echogram_writer_ = participant_->writer(Topic::echogram_line);
  settings_writer_ = participant_->writer(Topic::device_settings);
  alarm_writer_ = participant_->writer(Topic::alarm);
  result_writer_ = participant_->writer(Topic::command_result);
  listener_ = dds_create_listener(this);
  dds_lset_data_available(listener_, [](dds_entity_t, void* arg) {
    // A Cyclone thread: hand over to the io thread, once per burst.
    auto* self = static_cast<BusAdapter*>(arg);
    if (self->drain_posted_.exchange(true)) return;
    boost::asio::post(self->io_, [self, alive = self->alive_] {
      if (!*alive) return;
      self->drain_posted_ = false;
      self->drain();
    });
  });
  state_reader_ = participant_->reader(Topic::own_ship_state, listener_);
  command_reader_ = participant_->reader(Topic::instructor_command, listener_);

  for (Hub* hub : fleet) {
    auto s = std::make_unique<ShipBus>(*this, *hub);
    ShipBus* sp = s.get();
    hub->publishers.add(lifetime_.of(sp));
    publish_settings(*sp, settings_json(*hub));
    publish_alarms(*sp, true);
    ships_.push_back(std::move(s));
  }
  spdlog::info("bus: DDS domain {} partition '{}', sensor {}, {} ship(s)", options.bus.domain, options.bus.partition,
               options.sensor_id, ships_.size());
  if (ships_.empty() || ships_.front()->hub->control_token.empty())
    spdlog::warn("bus: no control_token configured: instructor commands on the bus are refused (they must be "
                 "signed with the token), and own-ship states are taken from any participant (docs/operations.md "
                 "\"Threat model\")");
  else
    spdlog::info("bus: instructor commands and own-ship states are taken when signed with the control token");
}

BusAdapter::~BusAdapter() {
  *alive_ = false;
  lifetime_.end();
  participant_.reset();  // deletes readers and writers; waits for running listener calls
  dds_delete_listener(listener_);
}

void BusAdapter::note_write(dds_return_t rc) {
  if (rc < 0) ++counters_.write_errors;
}

void BusAdapter::on_ping(ShipBus& s, const std::shared_ptr<const core::Ping>& ping, const core::Sounding& snd) {
  const Hub& hub = *s.hub;
  echotwin_bus_Sounding m{};
  const std::string& ship = hub.ship_id;
  m.ship_id = b::cstr(ship);
  m.sensor_id = b::cstr(options_.sensor_id);
  m.ping_number = ping ? ping->number : hub.ping_number;
  m.t_s = ping ? ping->t_s : snd.t_s;
  m.depth_below_transducer_m = or_nan(snd.depth_below_transducer_m);
  m.depth_below_surface_m = or_nan(snd.depth_below_surface_m());
  m.depth_below_keel_m = or_nan(snd.depth_below_keel_m());
  m.transducer_draft_m = snd.transducer_draft_m;
  m.range_m = snd.range_m;
  m.lat_deg = snd.position ? snd.position->lat_deg : b::not_given;
  m.lon_deg = snd.position ? snd.position->lon_deg : b::not_given;
  m.sediment = b::cstr(snd.sediment);
  m.no_depth = const_cast<char*>(no_depth_name(snd.no_depth));
  m.shallow_alarm = snd.shallow_alarm;
  note_write(dds_write(sounding_writer_, &m));
  ++counters_.soundings;

  if (ping && !ping->samples_db.empty()) {
    const auto e = echogram_bytes(ping->samples_db);
    echotwin_bus_EchogramLine l{};
    l.ship_id = b::cstr(ship);
    l.sensor_id = b::cstr(options_.sensor_id);
    l.ping_number = ping->number;
    l.t_s = ping->t_s;
    l.frequency_hz = ping->settings.frequency_hz;
    l.range_start_m = ping->range_start_m;
    l.range_step_m = ping->range_step_m;
    l.min_db = e.min_db;
    l.max_db = e.max_db;
    l.samples._length = l.samples._maximum = static_cast<std::uint32_t>(e.samples.size());
    l.samples._buffer = const_cast<std::uint8_t*>(e.samples.data());
    l.samples._release = false;
    note_write(dds_write(echogram_writer_, &l));
    ++counters_.echogram_lines;
  }
  publish_alarms(s, false);
}

void BusAdapter::publish_settings(ShipBus& s, const nlohmann::json& settings) {
  const std::string text = settings.dump();
  echotwin_bus_DeviceSettings m{};
  m.ship_id = b::cstr(s.hub->ship_id);
  m.sensor_id = b::cstr(options_.sensor_id);
  m.t_s = s.hub->tracker.input_time_of(clock_now_s(*s.hub));
  m.settings_json = b::cstr(text);
  note_write(dds_write(settings_writer_, &m));
  ++counters_.settings;
}

void BusAdapter::publish_alarms(ShipBus& s, bool force) {
  auto one = [&](AlarmSeen& seen, const AlarmState& now, const std::string& id) {
    if (!force && seen.published && seen.active == now.active && seen.acknowledged == now.acknowledged) return;
    seen = {now.active, now.acknowledged, true};
    echotwin_bus_Alarm m{};
    m.ship_id = b::cstr(s.hub->ship_id);
    m.sensor_id = b::cstr(options_.sensor_id);
    m.alarm_id = b::cstr(id);
    m.t_s = now.changed_t_s;
    m.active = now.active;
    m.acknowledged = now.acknowledged;
    note_write(dds_write(alarm_writer_, &m));
    ++counters_.alarms;
  };
  static const std::string shallow = "shallow", input_lost = "input_lost", deep = "deep", bottom_lost = "bottom_lost";
  one(s.shallow, s.hub->shallow_alarm, shallow);
  one(s.input_lost, s.hub->input_alarm, input_lost);
  one(s.deep, s.hub->deep_alarm, deep);  // the panel's alarms (issue 20), named as in /api/settings
  one(s.bottom_lost, s.hub->bottom_lost_alarm, bottom_lost);
}

void BusAdapter::drain() {
  // The daemon clock: the wall clock, or a playback's virtual one (bus input joins the recording's).
  const double now = ships_.empty() ? wall_clock_s() : clock_now_s(*ships_.front()->hub);
  b::take_each<echotwin_bus_OwnShipState>(state_reader_, [&](const echotwin_bus_OwnShipState& st, const dds_sample_info_t&) {
    const std::string_view id = st.ship_id ? st.ship_id : "";
    for (auto& s : ships_) {
      if (s->hub->ship_id != id) continue;
      // With a control token, only a state signed with it moves the ship (server/bus/auth.hpp):
      // the bus authenticates no participant, and a state steers the ship as much as a command.
      const std::string_view source = st.source_id ? st.source_id : "";
      const std::string refusal = echotwin::bus::state_refusal(s->hub->control_token, id, source,
                                                               b::state_fields(st), st.auth ? st.auth : "", now);
      if (!refusal.empty()) {
        ++counters_.states_refused;
        // Counted and logged (rate-limited) as input refused for its source, beside NMEA's.
        std::string what = "OwnShipState source_id=";
        what.append(source).append(": ").append(refusal);
        s->hub->ingest.on_refused(what, protocol::ParseError::source_not_allowed, now, "dds");
        return;
      }
      feed_tracker(s->hub->tracker, st, now);
      ++counters_.states_taken;
      return;
    }
    ++counters_.states_other_ship;
  });
  b::take_each<echotwin_bus_InstructorCommand>(command_reader_, [&](const echotwin_bus_InstructorCommand& c,
                                                                     const dds_sample_info_t&) {
    const std::string_view target = c.ship_id ? c.ship_id : "";
    const std::string command = c.command ? c.command : "";
    const auto args = nlohmann::json::parse(c.args_json ? c.args_json : "", nullptr, false);
    for (auto& s : ships_) {
      if (!target.empty() && s->hub->ship_id != target) continue;
      auto seen = std::find_if(s->answered.begin(), s->answered.end(),
                               [&](const auto& a) { return a.first == c.command_number; });
      CommandOutcome r;
      // Only a command signed with this daemon's control token is applied (server/bus/auth.hpp):
      // the bus authenticates no participant itself.
      const std::string refusal = echotwin::bus::command_refusal(
          s->hub->control_token, c.ship_id ? c.ship_id : "", c.command_number, c.t_s, command,
          c.args_json ? c.args_json : "", c.auth ? c.auth : "", wall_clock_s());
      if (!refusal.empty()) {
        r = CommandOutcome{false, refusal, ""};
        ++counters_.commands_refused;
        ++s->hub->out.bus_commands_refused;
        // Logged at most once a minute per ship: a flood of forged commands must not flood the log.
        if (wall_clock_s() - s->last_refusal_log_s >= 60.0) {
          s->last_refusal_log_s = wall_clock_s();
          spdlog::warn("bus: ship {}: instructor command {} '{}' refused: {} ({} refused so far)", s->hub->ship_id,
                       c.command_number, command, refusal, s->hub->out.bus_commands_refused);
        }
      } else if (seen != s->answered.end()) {
        r = seen->second;
        ++counters_.command_repeats;
      } else {
        r = args.is_discarded() ? CommandOutcome{false, "args_json is not JSON", ""}
                                : apply_instructor_command(*s->hub, command, args);
        spdlog::info("bus: ship {}: instructor command {} '{}': {}", s->hub->ship_id, c.command_number, command,
                     r.ok ? "applied" : r.error);
        s->answered.emplace_back(c.command_number, r);
        if (s->answered.size() > 64) s->answered.pop_front();
        ++counters_.commands;
      }
      echotwin_bus_CommandResult m{};
      m.ship_id = b::cstr(s->hub->ship_id);
      m.command_number = c.command_number;
      m.ok = r.ok;
      m.error = b::cstr(r.error);
      m.note = b::cstr(r.note);
      note_write(dds_write(result_writer_, &m));
    }
  });
}

}  // namespace echotwin::server::bus
