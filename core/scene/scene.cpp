#include "core/scene/scene.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/scene/json_reader.hpp"

namespace echotwin::core {

namespace {

constexpr const char* schema_name = "echotwin.scene/1";

GeoPoint parse_point(const nlohmann::json& v, const std::string& file, const std::string& ptr) {
  if (!v.is_array() || v.size() != 2) throw SceneError(file, ptr, "expected [lat_deg, lon_deg]");
  return {checked_number(v[0], file, ptr + "/0", -90.0, 90.0), checked_number(v[1], file, ptr + "/1", -180.0, 180.0)};
}

ShipConfig parse_ship(JsonReader r) {
  ShipConfig s;
  s.name = r.string("name", s.name);
  s.keel_draft_m = r.number("keel_draft_m", s.keel_draft_m, 0.0, 30.0);
  r.reject_unknown();
  return s;
}

TransducerConfig parse_transducer(JsonReader r) {
  TransducerConfig t;
  t.draft_m = r.number("draft_m", t.draft_m, 0.0, 30.0);
  t.beam_width_deg = r.number("beam_width_deg", t.beam_width_deg, 1.0, 90.0);
  if (r.has("frequencies_hz")) {
    const auto& v = r.raw("frequencies_hz");
    const std::string ptr = r.pointer_of("frequencies_hz");
    if (!v.is_array() || v.empty() || v.size() > 2) throw SceneError(r.file(), ptr, "expected an array of one or two frequencies");
    t.frequencies_hz.clear();
    for (std::size_t i = 0; i < v.size(); ++i)
      t.frequencies_hz.push_back(checked_number(v[i], r.file(), ptr + "/" + std::to_string(i), 1000.0, 1.0e6));
  }
  r.reject_unknown();
  return t;
}

std::vector<ChartSourceConfig> parse_charts(const nlohmann::json& v, const std::string& file, const std::string& ptr,
                                            const std::string& base_dir) {
  if (!v.is_array() || v.empty()) throw SceneError(file, ptr, "expected a non-empty array of chart sources");
  std::vector<ChartSourceConfig> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    JsonReader r(v[i], file, ptr + "/" + std::to_string(i));
    ChartSourceConfig c;
    c.kind = r.string("kind", "");
    if (c.kind != "builtin") r.fail("kind", "unknown chart kind '" + c.kind + "' (known: builtin)");
    r.reject_unknown();
    (void)base_dir;
    out.push_back(c);
  }
  return out;
}

DeviceConfig parse_device(JsonReader r) {
  DeviceConfig d;
  d.range_m = r.number("range_m", d.range_m, 1.0, 10000.0);
  d.alarm_depth_m = r.number("alarm_depth_m", d.alarm_depth_m, 0.0, 10000.0);
  const std::string ref = r.string("dpt_offset", "keel");
  if (ref == "keel") d.dpt_offset = DptOffsetRef::keel;
  else if (ref == "waterline") d.dpt_offset = DptOffsetRef::waterline;
  else r.fail("dpt_offset", "expected \"keel\" or \"waterline\", got \"" + ref + "\"");
  d.output_interval_s = r.number("output_interval_s", d.output_interval_s, 0.05, 60.0);
  d.input_timeout_s = r.number("input_timeout_s", d.input_timeout_s, 0.1, 3600.0);
  r.reject_unknown();
  return d;
}

RouteConfig parse_route(JsonReader r) {
  RouteConfig rt;
  rt.speed_kn = r.number("speed_kn", rt.speed_kn, 0.0, 60.0);
  rt.loop = r.boolean("loop", rt.loop);
  const auto& w = r.raw("waypoints");
  const std::string ptr = r.pointer_of("waypoints");
  if (!w.is_array() || w.size() < 2) throw SceneError(r.file(), ptr, "expected at least two [lat_deg, lon_deg] waypoints");
  for (std::size_t i = 0; i < w.size(); ++i) rt.waypoints.push_back(parse_point(w[i], r.file(), ptr + "/" + std::to_string(i)));
  r.reject_unknown();
  return rt;
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& file, const std::string& base_dir) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw SceneError(file, "", std::string("not valid JSON: ") + e.what());
  }
  JsonReader r(j, file, "");
  const std::string schema = r.string("schema", "");
  if (schema != schema_name) r.fail("schema", std::string("expected \"") + schema_name + "\", got \"" + schema + "\"");

  Scene s;
  s.name = r.string("name", s.name);
  if (r.has("ship")) s.ship = parse_ship(r.object("ship"));
  if (r.has("transducer")) s.transducer = parse_transducer(r.object("transducer"));
  if (r.has("charts")) s.charts = parse_charts(r.raw("charts"), file, "/charts", base_dir);
  if (r.has("device")) s.device = parse_device(r.object("device"));
  if (r.has("route")) s.route = parse_route(r.object("route"));
  if (r.has("inputs")) s.inputs = parse_inputs_config(r.object("inputs"));
  r.reject_unknown();

  if (s.transducer.draft_m > s.ship.keel_draft_m)
    throw SceneError(file, "/transducer/draft_m", "transducer below the keel (draft_m > ship.keel_draft_m)");
  return s;
}

Scene load_scene_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path, "", "cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const auto base = std::filesystem::path(path).parent_path().string();
  return parse_scene(ss.str(), path, base.empty() ? "." : base);
}

Scene embedded_default_scene() { return parse_scene(embedded_default_scene_json(), "<embedded default scene>", "."); }

}  // namespace echotwin::core
