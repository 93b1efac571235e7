// The daemon configuration file (docs/operations.md "Configuration"): strict JSON, every error
// names the file, the JSON pointer and the reason.

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/config.hpp"

namespace echotwin::server {

ConfigError::ConfigError(std::string file, std::string pointer, std::string reason)
    : std::runtime_error(file + ": " + (pointer.empty() ? "/" : pointer) + ": " + reason),
      file_(std::move(file)), pointer_(std::move(pointer)), reason_(std::move(reason)) {}

std::vector<ShipOptions> DaemonOptions::ships() const {
  std::vector<ShipOptions> v;
  ShipOptions s0;
  s0.id = ship0_id;
  s0.source_ids = ship0_source_ids;
  s0.scene = scene;
  s0.scene_label = scene_label;
  s0.nmea_in = nmea_in;
  s0.nmea_in_options = nmea_in_options;
  s0.nmea_out = nmea_out;
  s0.nmea_udp_out = nmea_udp_out;
  s0.nmea_serial_out = nmea_serial_out;
  s0.iec450_out = iec450_out;
  s0.echogram_out = echogram_out;
  s0.nmea = nmea;
  s0.twin = ship0_twin;
  v.push_back(std::move(s0));
  for (const auto& s : more_ships) v.push_back(s);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i].id.empty()) v[i].id = std::to_string(i);
  return v;
}

namespace {

using json = nlohmann::json;

class Reader {
 public:
  Reader(const std::string& file, const std::string& base) : file_(file), base_(base) {}
  [[noreturn]] void fail(const std::string& ptr, const std::string& why) const { throw ConfigError(file_, ptr, why); }

  void keys(const json& j, const std::string& ptr, std::initializer_list<const char*> allowed) const {
    if (!j.is_object()) fail(ptr, "must be an object");
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& [k, v] : j.items())
      if (!ok.count(k)) fail(ptr + "/" + k, "unknown key");
  }
  std::string str(const json& j, const std::string& ptr) const {
    if (!j.is_string()) fail(ptr, "must be a string");
    return j.get<std::string>();
  }
  double num(const json& j, const std::string& ptr, double lo, double hi) const {
    if (!j.is_number()) fail(ptr, "must be a number");
    const double v = j.get<double>();
    if (!(v >= lo && v <= hi)) fail(ptr, std::to_string(v) + " outside " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
  }
  std::size_t count(const json& j, const std::string& ptr, std::size_t lo, std::size_t hi) const {
    if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<long long>() >= 0)) fail(ptr, "must be a whole number");
    const auto v = j.get<std::size_t>();
    if (v < lo || v > hi) fail(ptr, std::to_string(v) + " outside " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
  }
  bool boolean(const json& j, const std::string& ptr) const {
    if (!j.is_boolean()) fail(ptr, "must be true or false");
    return j.get<bool>();
  }
  std::vector<std::string> strings(const json& j, const std::string& ptr) const {
    std::vector<std::string> v;
    if (j.is_string()) return {j.get<std::string>()};
    if (!j.is_array()) fail(ptr, "must be a string or an array of strings");
    for (std::size_t i = 0; i < j.size(); ++i) v.push_back(str(j[i], ptr + "/" + std::to_string(i)));
    return v;
  }
  std::vector<Endpoint> endpoints(const json& j, const std::string& ptr, const char* scheme, const char* allowed) const {
    std::vector<Endpoint> out;
    const auto texts = strings(j, ptr);
    for (std::size_t i = 0; i < texts.size(); ++i) {
      auto e = parse_endpoint(texts[i], scheme, allowed);
      if (!e) fail(ptr + (j.is_array() ? "/" + std::to_string(i) : ""), "'" + texts[i] + "' is not " + scheme + "://ADDR:PORT");
      out.push_back(*e);
    }
    return out;
  }
  std::string path(const std::string& p) const {
    if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
    return (std::filesystem::path(base_) / p).string();
  }

  void nmea(const json& j, const std::string& ptr, NmeaOutputConfig& n) const {
    keys(j, ptr, {"sentences", "interval_s", "alr", "alr_repeat_s", "hbt_interval_s", "talker"});
    if (j.contains("sentences")) {
      n.sentences = strings(j["sentences"], ptr + "/sentences");
      for (std::size_t i = 0; i < n.sentences.size(); ++i) {
        const auto& s = n.sentences[i];
        if (s != "DPT" && s != "DBT" && s != "DBS" && s != "DBK")
          fail(ptr + "/sentences/" + std::to_string(i), "'" + s + "' is not DPT, DBT, DBS or DBK");
      }
    }
    if (j.contains("interval_s")) n.interval_s = num(j["interval_s"], ptr + "/interval_s", 0.1, 60);
    if (j.contains("alr")) n.alr = boolean(j["alr"], ptr + "/alr");
    if (j.contains("alr_repeat_s")) n.alr_repeat_s = num(j["alr_repeat_s"], ptr + "/alr_repeat_s", 1, 3600);
    if (j.contains("hbt_interval_s")) n.hbt_interval_s = num(j["hbt_interval_s"], ptr + "/hbt_interval_s", 0, 3600);
    if (j.contains("talker")) {
      n.talker = str(j["talker"], ptr + "/talker");
      if (n.talker.size() != 2 || !std::isupper(static_cast<unsigned char>(n.talker[0])) ||
          !std::isupper(static_cast<unsigned char>(n.talker[1])))
        fail(ptr + "/talker", "must be two upper-case letters");
    }
  }

  void twin(const json& j, const std::string& ptr, TwinConfig& t) const {
    keys(j, ptr, {"real_transducer_draft_m", "real_keel_draft_m", "use_dpt_offset", "threshold_m", "raise_after_s",
                  "clear_below_m", "clear_after_s", "max_pair_gap_s", "stale_after_s", "real_sources"});
    t.enabled = true;  // a "twin" object, even empty, makes the input's depth sentences the real sounder
    if (j.contains("real_transducer_draft_m"))
      t.real_transducer_draft_m = num(j["real_transducer_draft_m"], ptr + "/real_transducer_draft_m", 0, 50);
    if (j.contains("real_keel_draft_m")) t.real_keel_draft_m = num(j["real_keel_draft_m"], ptr + "/real_keel_draft_m", 0, 50);
    if (j.contains("use_dpt_offset")) t.use_dpt_offset = boolean(j["use_dpt_offset"], ptr + "/use_dpt_offset");
    if (j.contains("threshold_m")) t.threshold_m = num(j["threshold_m"], ptr + "/threshold_m", 0.01, 1000);
    if (j.contains("raise_after_s")) t.raise_after_s = num(j["raise_after_s"], ptr + "/raise_after_s", 0, 3600);
    if (j.contains("clear_below_m")) t.clear_below_m = num(j["clear_below_m"], ptr + "/clear_below_m", 0, 1000);
    else t.clear_below_m = std::min(t.clear_below_m, t.threshold_m);
    if (j.contains("clear_after_s")) t.clear_after_s = num(j["clear_after_s"], ptr + "/clear_after_s", 0, 3600);
    if (j.contains("max_pair_gap_s")) t.max_pair_gap_s = num(j["max_pair_gap_s"], ptr + "/max_pair_gap_s", 0.1, 60);
    if (j.contains("stale_after_s")) t.stale_after_s = num(j["stale_after_s"], ptr + "/stale_after_s", 0.1, 3600);
    if (j.contains("real_sources")) t.real_sources = strings(j["real_sources"], ptr + "/real_sources");
    if (t.clear_below_m > t.threshold_m)
      fail(ptr + "/clear_below_m", std::to_string(t.clear_below_m) + " above threshold_m " + std::to_string(t.threshold_m) +
                                       " (it clears below what raises)");
  }

  std::vector<Iec450OutputConfig> iec450(const json& j, const std::string& ptr) const {
    std::vector<Iec450OutputConfig> v;
    if (!j.is_array()) fail(ptr, "must be an array of objects");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const auto p = ptr + "/" + std::to_string(i);
      keys(j[i], p, {"group", "port", "source_id", "interface", "ttl"});
      Iec450OutputConfig c;
      if (j[i].contains("group")) c.group = str(j[i]["group"], p + "/group");
      if (j[i].contains("port")) c.port = static_cast<std::uint16_t>(count(j[i]["port"], p + "/port", 1, 65535));
      if (j[i].contains("source_id")) {
        c.source_id = str(j[i]["source_id"], p + "/source_id");
        if (c.source_id.size() != 6) fail(p + "/source_id", "must be a talker and four digits, e.g. SD0001");
      }
      if (j[i].contains("interface")) c.interface = str(j[i]["interface"], p + "/interface");
      if (j[i].contains("ttl")) c.ttl = static_cast<int>(count(j[i]["ttl"], p + "/ttl", 1, 255));
      v.push_back(c);
    }
    return v;
  }

  void ship(const json& j, const std::string& ptr, ShipOptions& s) const {
    keys(j, ptr, {"id", "scene", "nmea_in", "nmea_allow", "nmea_in_interface", "source_ids", "nmea_out", "nmea_udp_out", "nmea_serial_out",
                  "iec450_out", "echogram_out", "nmea", "twin"});
    if (j.contains("id")) s.id = str(j["id"], ptr + "/id");
    if (j.contains("scene")) {
      const auto p = str(j["scene"], ptr + "/scene");
      if (p == "builtin") {
        s.scene = core::embedded_default_scene();
        s.scene_label = "embedded default";
      } else {
        try {
          s.scene = core::load_scene_file(path(p));
          s.scene_label = path(p);
        } catch (const core::SceneError& e) {
          fail(ptr + "/scene", e.what());
        }
      }
    }
    if (j.contains("nmea_in")) s.nmea_in = endpoints(j["nmea_in"], ptr + "/nmea_in", "udp", "udp");
    if (j.contains("nmea_allow")) s.nmea_in_options.allow = strings(j["nmea_allow"], ptr + "/nmea_allow");
    if (j.contains("nmea_in_interface")) s.nmea_in_options.multicast_interface = str(j["nmea_in_interface"], ptr + "/nmea_in_interface");
    if (j.contains("source_ids")) s.source_ids = strings(j["source_ids"], ptr + "/source_ids");
    if (j.contains("nmea_out")) s.nmea_out = endpoints(j["nmea_out"], ptr + "/nmea_out", "tcp", "tcp");
    if (j.contains("nmea_udp_out")) s.nmea_udp_out = endpoints(j["nmea_udp_out"], ptr + "/nmea_udp_out", "udp", "udp");
    if (j.contains("nmea_serial_out")) {
      const auto texts = strings(j["nmea_serial_out"], ptr + "/nmea_serial_out");
      for (std::size_t i = 0; i < texts.size(); ++i) {
        std::string why;
        auto c = parse_serial_output(texts[i], &why);
        if (!c) fail(ptr + "/nmea_serial_out/" + std::to_string(i), why);
        s.nmea_serial_out.push_back(*c);
      }
    }
    if (j.contains("iec450_out")) s.iec450_out = iec450(j["iec450_out"], ptr + "/iec450_out");
    if (j.contains("echogram_out")) s.echogram_out = endpoints(j["echogram_out"], ptr + "/echogram_out", "tcp", "tcp,udp");
    if (j.contains("nmea")) nmea(j["nmea"], ptr + "/nmea", s.nmea);
    if (j.contains("twin")) twin(j["twin"], ptr + "/twin", s.twin);
  }

 private:
  std::string file_, base_;
};

}  // namespace

void apply_config_text(DaemonOptions& o, const std::string& text, const std::string& file, const std::string& base_dir) {
  Reader r(file, base_dir);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    r.fail("", std::string("not JSON: ") + e.what());
  }
  r.keys(j, "", {"schema", "http", "http_allowed_hosts", "http_allowed_origins", "control_token", "logbook", "engine_threads", "fanout_threads", "seed", "degrade", "limits", "ships", "play"});
  if (!j.contains("schema") || !j["schema"].is_string() || j["schema"] != "echotwin.daemon/1")
    r.fail("/schema", "must be \"echotwin.daemon/1\"");
  if (j.contains("http")) o.http = r.endpoints(j["http"], "/http", "tcp", "tcp,http");
  if (j.contains("http_allowed_hosts")) {
    o.http_allowed_hosts = r.strings(j["http_allowed_hosts"], "/http_allowed_hosts");
    for (std::size_t i = 0; i < o.http_allowed_hosts.size(); ++i) {
      const auto& h = o.http_allowed_hosts[i];
      if (h.empty() || h.find_first_of(":/ *") != std::string::npos)
        r.fail("/http_allowed_hosts/" + std::to_string(i), "'" + h + "' is not a host name (no port, scheme or wildcard)");
    }
  }
  if (j.contains("http_allowed_origins")) {
    o.http_allowed_origins = r.strings(j["http_allowed_origins"], "/http_allowed_origins");
    for (std::size_t i = 0; i < o.http_allowed_origins.size(); ++i) {
      const auto& a = o.http_allowed_origins[i];
      const bool scheme = a.rfind("http://", 0) == 0 || a.rfind("https://", 0) == 0;
      const auto rest = a.substr(a.find("//") == std::string::npos ? 0 : a.find("//") + 2);
      if (!scheme || rest.empty() || rest.find_first_of("/ *") != std::string::npos)
        r.fail("/http_allowed_origins/" + std::to_string(i),
               "'" + a + "' is not an origin (scheme://host[:port], no path, no wildcard)");
    }
  }
  if (j.contains("control_token")) {
    o.control_token = r.str(j["control_token"], "/control_token");
    if (!o.control_token.empty() && o.control_token.size() < 8) r.fail("/control_token", "must have at least 8 characters");
  }
  if (j.contains("logbook")) {
    const auto& l = j["logbook"];
    r.keys(l, "/logbook", {"path", "retention_h"});
    if (l.contains("path")) o.logbook_path = r.path(r.str(l["path"], "/logbook/path"));
    if (l.contains("retention_h")) o.logbook_retention_s = 3600.0 * r.num(l["retention_h"], "/logbook/retention_h", 12, 24 * 366);
  }
  if (j.contains("play")) {
    // A recording as the input of every ship (server/playback.hpp; echotwind --play).
    const auto& p = j["play"];
    r.keys(p, "/play", {"file", "speed", "paused"});
    if (!p.contains("file")) r.fail("/play/file", "missing: the record file to play");
    o.play.path = r.path(r.str(p["file"], "/play/file"));
    if (p.contains("speed")) {
      if (p["speed"].is_string() && p["speed"] == "asap") o.play.speed = 0.0;
      else if (p["speed"].is_number()) o.play.speed = r.num(p["speed"], "/play/speed", 0.01, 10000);
      else r.fail("/play/speed", "must be a number 0.01..10000 or \"asap\"");
    }
    if (p.contains("paused")) o.play.paused = r.boolean(p["paused"], "/play/paused");
  }
  if (j.contains("engine_threads")) o.engine_threads = static_cast<unsigned>(r.count(j["engine_threads"], "/engine_threads", 0, 256));
  if (j.contains("fanout_threads"))
    o.fanout_threads = static_cast<unsigned>(r.count(j["fanout_threads"], "/fanout_threads", 0, 256));
  if (j.contains("seed")) o.seed = r.count(j["seed"], "/seed", 0, std::numeric_limits<std::uint32_t>::max());
  if (j.contains("degrade")) o.degrade = r.boolean(j["degrade"], "/degrade");
  if (j.contains("limits")) {
    const auto& l = j["limits"];
    r.keys(l, "/limits", {"max_connections", "max_connections_per_address", "max_request_bytes", "echogram_queue_frames", "echogram_drop_limit",
                          "echogram_send_buffer_bytes", "nmea_queue_buffers", "nmea_drop_limit", "nmea_send_buffer_bytes"});
    auto& L = o.limits;
    if (l.contains("max_connections")) L.max_connections = r.count(l["max_connections"], "/limits/max_connections", 1, 1000000);
    if (l.contains("max_connections_per_address"))
      L.max_connections_per_address = r.count(l["max_connections_per_address"], "/limits/max_connections_per_address", 1, 100000);
    if (l.contains("max_request_bytes")) L.max_request_bytes = r.count(l["max_request_bytes"], "/limits/max_request_bytes", 16, 65535);
    if (l.contains("echogram_queue_frames"))
      L.echogram_queue_frames = r.count(l["echogram_queue_frames"], "/limits/echogram_queue_frames", 1, 100000);
    if (l.contains("echogram_drop_limit"))
      L.echogram_drop_limit = r.count(l["echogram_drop_limit"], "/limits/echogram_drop_limit", 1, 1000000);
    if (l.contains("nmea_queue_buffers"))
      L.nmea_queue_buffers = r.count(l["nmea_queue_buffers"], "/limits/nmea_queue_buffers", 1, 100000);
    if (l.contains("nmea_drop_limit")) L.nmea_drop_limit = r.count(l["nmea_drop_limit"], "/limits/nmea_drop_limit", 1, 1000000);
    // Socket send buffers: 0 leaves the kernel's autotuning; below 2 KiB Linux raises it to its
    // minimum anyway.
    for (const auto& [key, field] : {std::pair<const char*, std::size_t*>{"nmea_send_buffer_bytes", &L.nmea_send_buffer_bytes},
                                     {"echogram_send_buffer_bytes", &L.echogram_send_buffer_bytes}}) {
      if (!l.contains(key)) continue;
      const std::string ptr = std::string("/limits/") + key;
      *field = r.count(l[key], ptr, 0, 64 << 20);
      if (*field > 0 && *field < 2048) r.fail(ptr, std::to_string(*field) + " outside 2048..67108864 (or 0: the kernel's)");
    }
  }
  if (j.contains("ships")) {
    const auto& s = j["ships"];
    if (!s.is_array() || s.empty()) r.fail("/ships", "must be a non-empty array of ships");
    if (s.size() > 1000) r.fail("/ships", "at most 1000 ships");
    std::set<std::string> ids;
    o.more_ships.clear();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto ptr = "/ships/" + std::to_string(i);
      ShipOptions sh;
      if (i == 0) {
        auto all = o.ships();
        sh = all.front();
      } else {
        sh.nmea_in.clear();
        sh.nmea_out.clear();
        sh.echogram_out.clear();
        sh.scene = o.scene;
        sh.scene_label = o.scene_label;
      }
      r.ship(s[i], ptr, sh);
      if (sh.id.empty()) sh.id = std::to_string(i);
      if (!ids.insert(sh.id).second) r.fail(ptr + "/id", "'" + sh.id + "' names two ships");
      if (i == 0) {
        o.scene = sh.scene;
        o.scene_label = sh.scene_label;
        o.nmea_in = sh.nmea_in;
        o.nmea_in_options = sh.nmea_in_options;
        o.nmea_out = sh.nmea_out;
        o.nmea_udp_out = sh.nmea_udp_out;
        o.nmea_serial_out = sh.nmea_serial_out;
        o.iec450_out = sh.iec450_out;
        o.echogram_out = sh.echogram_out;
        o.nmea = sh.nmea;
        o.ship0_id = sh.id;
        o.ship0_source_ids = sh.source_ids;
        o.ship0_twin = sh.twin;
      } else {
        o.more_ships.push_back(std::move(sh));
      }
    }
  }
}

void apply_control_token_environment(DaemonOptions& o) {
  // A container or a systemd credential hands the secret over in the environment or a file, never
  // in an image's config (docs/operations.md "Control and access"). Either replaces the config's.
  const char* value = std::getenv("ECHOTWIN_CONTROL_TOKEN");
  const char* file = std::getenv("ECHOTWIN_CONTROL_TOKEN_FILE");
  if (value && *value && file && *file)
    throw ConfigError("ECHOTWIN_CONTROL_TOKEN_FILE", "", "set together with ECHOTWIN_CONTROL_TOKEN; give one of them");
  std::string token, source;
  if (value && *value) {
    token = value;
    source = "ECHOTWIN_CONTROL_TOKEN";
  } else if (file && *file) {
    std::ifstream f(file);
    std::stringstream ss;
    if (!f || !(ss << f.rdbuf())) throw ConfigError(file, "", "cannot read the control token file (ECHOTWIN_CONTROL_TOKEN_FILE)");
    token = ss.str();
    // A secret written by echo or a secret store ends with a newline, which is not the token's.
    while (!token.empty() && (token.back() == '\n' || token.back() == '\r')) token.pop_back();
    source = file;
  } else {
    return;  // unset or empty: the config's token, if any (empty there too = no remote control)
  }
  if (token.size() < 8) throw ConfigError(source, "", "the control token must have at least 8 characters");
  o.control_token = token;
}

void apply_config_file(DaemonOptions& o, const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError(path, "", "cannot read the file");
  std::stringstream ss;
  ss << f.rdbuf();
  const auto dir = std::filesystem::path(path).parent_path().string();
  apply_config_text(o, ss.str(), path, dir.empty() ? "." : dir);
}

}  // namespace echotwin::server
