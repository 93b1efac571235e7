#include "core/scene/inputs_config.hpp"

#include "core/scene/json_reader.hpp"

namespace echotwin::core {

namespace {

double sign(JsonReader& r, const std::string& key) {
  const double s = r.number(key, 1.0, -1.0, 1.0);
  if (s != 1.0 && s != -1.0) r.fail(key, "expected 1 or -1");
  return s;
}

/// The "plausibility" object over base: each key given replaces base's value, within the same bounds.
PlausibilityLimits parse_limits(JsonReader p, PlausibilityLimits l) {
  l.max_speed_kn = p.number("max_speed_kn", l.max_speed_kn, 1.0, 1000.0);
  l.max_rot_deg_per_min = p.number("max_rot_deg_per_min", l.max_rot_deg_per_min, 1.0, 100000.0);
  l.max_roll_deg = p.number("max_roll_deg", l.max_roll_deg, 1.0, 180.0);
  l.max_pitch_deg = p.number("max_pitch_deg", l.max_pitch_deg, 1.0, 90.0);
  l.max_heave_m = p.number("max_heave_m", l.max_heave_m, 0.1, 100.0);
  l.max_depth_m = p.number("max_depth_m", l.max_depth_m, 1.0, 20000.0);
  l.max_future_s = p.number("max_future_s", l.max_future_s, 1.0, 86400.0 * 3660);
  l.max_past_s = p.number("max_past_s", l.max_past_s, 0.0, 86400.0 * 36600);
  p.reject_unknown();
  return l;
}

SourceRule parse_rule(JsonReader r, const PlausibilityLimits& scene_limits) {
  SourceRule s;
  s.sender = r.string("sender", "");
  s.tag_source = r.string("tag_source", "");
  s.talker = r.string("talker", "");
  s.sentence = r.string("sentence", "");
  const double p = r.number("priority", 0.0, -1000.0, 1000.0);
  if (p != static_cast<int>(p)) r.fail("priority", "expected an integer");
  s.priority = static_cast<int>(p);
  s.roll_sign = sign(r, "roll_sign");
  s.pitch_sign = sign(r, "pitch_sign");
  s.heave_sign = sign(r, "heave_sign");
  s.allow_missing_checksum = r.boolean("allow_missing_checksum", false);
  if (r.has("plausibility")) s.plausibility = parse_limits(r.object("plausibility"), scene_limits);
  r.reject_unknown();
  return s;
}

}  // namespace

InputsConfig parse_inputs_config(JsonReader r) {
  InputsConfig c;
  c.stale_after_s = r.number("stale_after_s", c.stale_after_s, 0.1, 3600.0);
  c.max_extrapolation_s = r.number("max_extrapolation_s", c.max_extrapolation_s, 0.0, 60.0);
  c.max_time_jump_s = r.number("max_time_jump_s", c.max_time_jump_s, 1.0, 86400.0 * 365);
  c.gap_after_s = r.number("gap_after_s", c.gap_after_s, 0.1, 86400.0);
  c.attitude_stale_after_s = r.number("attitude_stale_after_s", c.attitude_stale_after_s, 0.1, 3600.0);
  // Before the sources: a rule's own limits start from the scene-wide ones, whatever the key order.
  if (r.has("plausibility")) c.plausibility = parse_limits(r.object("plausibility"), c.plausibility);
  if (r.has("sources")) {
    const auto& v = r.raw("sources");
    const std::string ptr = r.pointer_of("sources");
    if (!v.is_array()) throw SceneError(r.file(), ptr, "expected an array of source rules");
    for (std::size_t i = 0; i < v.size(); ++i) c.sources.push_back(
          parse_rule(JsonReader(v[i], r.file(), ptr + "/" + std::to_string(i)), c.plausibility));
  }
  r.reject_unknown();
  return c;
}

}  // namespace echotwin::core
