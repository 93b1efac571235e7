#include "server/bus/dds.hpp"

#include <algorithm>

#include "server/bus/auth.hpp"

namespace echotwin::bus {

namespace {

const dds_topic_descriptor_t* descriptor(Topic t) {
  switch (t) {
    case Topic::own_ship_state: return &echotwin_bus_OwnShipState_desc;
    case Topic::sounding: return &echotwin_bus_Sounding_desc;
    case Topic::echogram_line: return &echotwin_bus_EchogramLine_desc;
    case Topic::device_settings: return &echotwin_bus_DeviceSettings_desc;
    case Topic::alarm: return &echotwin_bus_Alarm_desc;
    case Topic::instructor_command: return &echotwin_bus_InstructorCommand_desc;
    case Topic::command_result: return &echotwin_bus_CommandResult_desc;
  }
  return nullptr;
}

dds_entity_t check(dds_entity_t e, const char* what) {
  if (e < 0) throw DdsError(std::string(what) + ": " + dds_strretcode(e));
  return e;
}

std::string str(const char* s) { return s ? std::string(s) : std::string(); }

}  // namespace

const char* topic_name(Topic t) {
  switch (t) {
    case Topic::own_ship_state: return "echotwin/OwnShipState";
    case Topic::sounding: return "echotwin/Sounding";
    case Topic::echogram_line: return "echotwin/EchogramLine";
    case Topic::device_settings: return "echotwin/DeviceSettings";
    case Topic::alarm: return "echotwin/Alarm";
    case Topic::instructor_command: return "echotwin/InstructorCommand";
    case Topic::command_result: return "echotwin/CommandResult";
  }
  return "?";
}

const char* topic_short_name(Topic t) {
  switch (t) {
    case Topic::own_ship_state: return "own_ship_state";
    case Topic::sounding: return "sounding";
    case Topic::echogram_line: return "echogram_line";
    case Topic::device_settings: return "device_settings";
    case Topic::alarm: return "alarm";
    case Topic::instructor_command: return "instructor_command";
    case Topic::command_result: return "command_result";
  }
  return "?";
}

dds_qos_t* topic_qos(Topic t) {
  dds_qos_t* q = dds_create_qos();
  switch (t) {
    case Topic::sounding:
    case Topic::device_settings:
    case Topic::alarm:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case Topic::echogram_line:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, echogram_history);
      break;
    case Topic::own_ship_state:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Topic::instructor_command:
    case Topic::command_result:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 16);
      break;
  }
  return q;
}

Participant::Participant(const BusConfig& config) {
  participant_ = check(dds_create_participant(config.domain, nullptr, nullptr), "dds_create_participant");
  try {
    dds_qos_t* q = dds_create_qos();
    if (!config.partition.empty()) dds_qset_partition1(q, config.partition.c_str());
    const dds_entity_t pub = dds_create_publisher(participant_, q, nullptr);
    const dds_entity_t sub = dds_create_subscriber(participant_, q, nullptr);
    dds_delete_qos(q);
    publisher_ = check(pub, "dds_create_publisher");
    subscriber_ = check(sub, "dds_create_subscriber");
  } catch (...) {
    dds_delete(participant_);
    throw;
  }
}

Participant::~Participant() { dds_delete(participant_); }

dds_entity_t Participant::topic(Topic t) {
  auto& e = topics_[static_cast<int>(t)];
  if (e == 0) {
    // The topic QoS matters for matching in some DDS stacks; give it the writers' durability.
    dds_qos_t* q = topic_qos(t);
    e = check(dds_create_topic(participant_, descriptor(t), topic_name(t), q, nullptr), "dds_create_topic");
    dds_delete_qos(q);
  }
  return e;
}

dds_entity_t Participant::writer(Topic t) {
  dds_qos_t* q = topic_qos(t);
  const dds_entity_t w = dds_create_writer(publisher_, topic(t), q, nullptr);
  dds_delete_qos(q);
  return check(w, "dds_create_writer");
}

dds_entity_t Participant::reader(Topic t, const dds_listener_t* listener) {
  dds_qos_t* q = topic_qos(t);
  const dds_entity_t r = dds_create_reader(subscriber_, topic(t), q, listener);
  dds_delete_qos(q);
  return check(r, "dds_create_reader");
}

nlohmann::json to_json(const echotwin_bus_OwnShipState& s) {
  return {{"ship_id", str(s.ship_id)}, {"source_id", str(s.source_id)}, {"t_s", num(s.t_s)},
          {"lat_deg", num(s.lat_deg)}, {"lon_deg", num(s.lon_deg)}, {"heading_deg", num(s.heading_deg)},
          {"sog_kn", num(s.sog_kn)}, {"cog_deg", num(s.cog_deg)}, {"rot_deg_per_min", num(s.rot_deg_per_min)},
          {"stw_kn", num(s.stw_kn)}, {"roll_deg", num(s.roll_deg)}, {"pitch_deg", num(s.pitch_deg)},
          {"heave_m", num(s.heave_m)}, {"signed", s.auth != nullptr && s.auth[0] != '\0'}};
}

StateFields state_fields(const echotwin_bus_OwnShipState& s) {
  return {s.t_s,    s.lat_deg, s.lon_deg,  s.heading_deg, s.sog_kn, s.cog_deg,
          s.rot_deg_per_min, s.stw_kn, s.roll_deg, s.pitch_deg, s.heave_m};
}

nlohmann::json to_json(const echotwin_bus_Sounding& s) {
  return {{"ship_id", str(s.ship_id)},
          {"sensor_id", str(s.sensor_id)},
          {"ping_number", s.ping_number},
          {"t_s", num(s.t_s)},
          {"depth_below_transducer_m", num(s.depth_below_transducer_m)},
          {"depth_below_surface_m", num(s.depth_below_surface_m)},
          {"depth_below_keel_m", num(s.depth_below_keel_m)},
          {"transducer_draft_m", num(s.transducer_draft_m)},
          {"range_m", num(s.range_m)},
          {"lat_deg", num(s.lat_deg)},
          {"lon_deg", num(s.lon_deg)},
          {"sediment", str(s.sediment)},
          {"no_depth", str(s.no_depth)},
          {"shallow_alarm", s.shallow_alarm}};
}

nlohmann::json to_json(const echotwin_bus_EchogramLine& s, bool with_samples) {
  nlohmann::json j{{"ship_id", str(s.ship_id)},       {"sensor_id", str(s.sensor_id)},
                   {"ping_number", s.ping_number},    {"t_s", num(s.t_s)},
                   {"frequency_hz", num(s.frequency_hz)}, {"range_start_m", num(s.range_start_m)},
                   {"range_step_m", num(s.range_step_m)}, {"min_db", num(s.min_db)},
                   {"max_db", num(s.max_db)},         {"sample_count", s.samples._length}};
  if (s.samples._length > 0) {
    const auto* b = s.samples._buffer;
    j["strongest_sample"] = std::max_element(b, b + s.samples._length) - b;
  }
  if (with_samples) j["samples"] = std::vector<std::uint8_t>(s.samples._buffer, s.samples._buffer + s.samples._length);
  return j;
}

nlohmann::json to_json(const echotwin_bus_DeviceSettings& s) {
  nlohmann::json j{{"ship_id", str(s.ship_id)}, {"sensor_id", str(s.sensor_id)}, {"t_s", num(s.t_s)}};
  // The payload is JSON that the daemon wrote; a foreign writer's text that does not parse is
  // shown as a string rather than dropped.
  j["settings"] = nlohmann::json::parse(str(s.settings_json), nullptr, false);
  if (j["settings"].is_discarded()) j["settings"] = str(s.settings_json);
  return j;
}

nlohmann::json to_json(const echotwin_bus_Alarm& s) {
  return {{"ship_id", str(s.ship_id)}, {"sensor_id", str(s.sensor_id)}, {"alarm_id", str(s.alarm_id)},
          {"t_s", num(s.t_s)},         {"active", s.active},             {"acknowledged", s.acknowledged}};
}

nlohmann::json to_json(const echotwin_bus_InstructorCommand& s) {
  nlohmann::json j{{"ship_id", str(s.ship_id)}, {"command_number", s.command_number}, {"t_s", num(s.t_s)},
                   {"command", str(s.command)}, {"signed", s.auth && *s.auth}};
  j["args"] = nlohmann::json::parse(str(s.args_json), nullptr, false);
  if (j["args"].is_discarded()) j["args"] = str(s.args_json);
  return j;
}

nlohmann::json to_json(const echotwin_bus_CommandResult& s) {
  return {{"ship_id", str(s.ship_id)}, {"command_number", s.command_number}, {"ok", s.ok},
          {"error", str(s.error)},     {"note", str(s.note)}};
}

dds_return_t write_own_ship(dds_entity_t writer, const OwnShipValue& v, std::string_view token) {
  echotwin_bus_OwnShipState s{};
  s.ship_id = cstr(v.ship_id);
  s.source_id = cstr(v.source_id);
  s.t_s = v.t_s;
  s.lat_deg = v.lat_deg;
  s.lon_deg = v.lon_deg;
  s.heading_deg = v.heading_deg;
  s.sog_kn = v.sog_kn;
  s.cog_deg = v.cog_deg;
  s.rot_deg_per_min = v.rot_deg_per_min;
  s.stw_kn = v.stw_kn;
  s.roll_deg = v.roll_deg;
  s.pitch_deg = v.pitch_deg;
  s.heave_m = v.heave_m;
  const std::string auth = token.empty() ? std::string() : sign_state(token, v.ship_id, v.source_id, state_fields(s));
  s.auth = cstr(auth);
  return dds_write(writer, &s);
}

}  // namespace echotwin::bus
