// echotwin nmea: the NMEA input side from the command line (DESIGN §5.6).
//   decode [--input F]          one JSON object per input line: the decoded fields with units, or
//                               the reason the line was refused
//   state [--input F] [--every] the own-ship estimator fed with the lines; its state as JSON, then
//                               a summary of what was accepted, refused and unknown
// Lines starting with '#' (gpsd's log headers) and blank lines are skipped.

#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "clients/cli/command.hpp"
#include "core/scene/scene.hpp"
#include "core/ship/own_ship.hpp"
#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"

namespace echotwin::cli {

namespace {

using nlohmann::json;
using namespace protocol;

struct NmeaArgs {
  std::string input;  // empty: stdin
  std::string scene_path;
  bool every = false;
  bool allow_missing_checksum = false;
};

template <class T>
json opt(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}
json pos_lat(const std::optional<core::GeoPoint>& p) { return p ? json(p->lat_deg) : json(nullptr); }
json pos_lon(const std::optional<core::GeoPoint>& p) { return p ? json(p->lon_deg) : json(nullptr); }
json opt_char(const std::optional<char>& c) { return c ? json(std::string(1, *c)) : json(nullptr); }
json date_json(const std::optional<CalendarDate>& d) {
  if (!d) return nullptr;
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02d", d->year, d->month, d->day);
  return buf;
}

struct Fields {
  json operator()(const Gga& g) const {
    return {{"utc_time_of_day_s", opt(g.utc_time_of_day_s)}, {"lat_deg", pos_lat(g.position)}, {"lon_deg", pos_lon(g.position)},
            {"quality", g.quality}, {"satellites", opt(g.satellites)}, {"hdop", opt(g.hdop)},
            {"altitude_m", opt(g.altitude_m)}, {"geoid_separation_m", opt(g.geoid_separation_m)}};
  }
  json operator()(const Rmc& r) const {
    return {{"utc_time_of_day_s", opt(r.utc_time_of_day_s)}, {"valid", r.valid}, {"lat_deg", pos_lat(r.position)},
            {"lon_deg", pos_lon(r.position)}, {"sog_kn", opt(r.sog_kn)}, {"cog_deg", opt(r.cog_deg)},
            {"date", date_json(r.date)}, {"magnetic_variation_deg", opt(r.magnetic_variation_deg)}, {"mode", opt_char(r.mode)}};
  }
  json operator()(const Gll& g) const {
    return {{"lat_deg", pos_lat(g.position)}, {"lon_deg", pos_lon(g.position)},
            {"utc_time_of_day_s", opt(g.utc_time_of_day_s)}, {"valid", g.valid}, {"mode", opt_char(g.mode)}};
  }
  json operator()(const Gns& g) const {
    return {{"utc_time_of_day_s", opt(g.utc_time_of_day_s)}, {"lat_deg", pos_lat(g.position)}, {"lon_deg", pos_lon(g.position)},
            {"mode", g.mode}, {"valid", g.valid()}, {"satellites", opt(g.satellites)}, {"hdop", opt(g.hdop)},
            {"altitude_m", opt(g.altitude_m)}, {"geoid_separation_m", opt(g.geoid_separation_m)}};
  }
  json operator()(const Hdt& h) const { return {{"heading_deg", opt(h.heading_deg)}}; }
  json operator()(const Hdg& h) const {
    return {{"magnetic_heading_deg", opt(h.magnetic_heading_deg)}, {"deviation_deg", opt(h.deviation_deg)},
            {"variation_deg", opt(h.variation_deg)}, {"true_heading_deg", opt(h.true_heading_deg())}};
  }
  json operator()(const Ths& t) const {
    return {{"heading_deg", opt(t.heading_deg)}, {"mode", std::string(1, t.mode)}, {"valid", t.valid()}};
  }
  json operator()(const Vtg& v) const {
    return {{"cog_true_deg", opt(v.cog_true_deg)}, {"cog_magnetic_deg", opt(v.cog_magnetic_deg)}, {"sog_kn", opt(v.sog_kn)},
            {"sog_kmh", opt(v.sog_kmh)}, {"mode", opt_char(v.mode)}, {"old_form", v.old_form}, {"valid", v.valid()}};
  }
  json operator()(const Vhw& v) const {
    return {{"heading_true_deg", opt(v.heading_true_deg)}, {"heading_magnetic_deg", opt(v.heading_magnetic_deg)},
            {"stw_kn", opt(v.stw_kn)}, {"stw_kmh", opt(v.stw_kmh)}};
  }
  json operator()(const Rot& r) const { return {{"rate_deg_per_min", opt(r.rate_deg_per_min)}, {"valid", r.valid}}; }
  json operator()(const Zda& z) const {
    return {{"utc_time_of_day_s", opt(z.utc_time_of_day_s)}, {"date", date_json(z.date)}, {"zone_hours", opt(z.zone_hours)},
            {"zone_minutes", opt(z.zone_minutes)}, {"utc_epoch_s", opt(z.utc_epoch_s())}};
  }
  json operator()(const Xdr& x) const {
    json m = json::array();
    for (std::size_t i = 0; i < x.count; ++i) {
      const auto& e = x.measurements[i];
      const auto a = xdr_attitude(e);
      m.push_back({{"type", std::string(1, e.type)}, {"value", opt(e.value)}, {"unit", e.unit}, {"name", e.name},
                   {"attitude", a == XdrAttitude::roll ? json("roll_deg") : a == XdrAttitude::pitch ? json("pitch_deg") : json(nullptr)}});
    }
    return {{"measurements", m}};
  }
  json operator()(const Psxn23& p) const {
    return {{"roll_deg", opt(p.roll_deg)}, {"pitch_deg", opt(p.pitch_deg)}, {"heading_deg", opt(p.heading_deg)},
            {"heave_down_m", opt(p.heave_down_m)}};
  }
  json operator()(const Pashr& p) const {
    return {{"utc_time_of_day_s", opt(p.utc_time_of_day_s)}, {"heading_deg", opt(p.heading_deg)}, {"roll_deg", opt(p.roll_deg)},
            {"pitch_deg", opt(p.pitch_deg)}, {"heave_m", opt(p.heave_m)}, {"roll_sd_deg", opt(p.roll_sd_deg)},
            {"pitch_sd_deg", opt(p.pitch_sd_deg)}, {"heading_sd_deg", opt(p.heading_sd_deg)},
            {"aiding_status", opt(p.aiding_status)}, {"imu_status", opt(p.imu_status)}};
  }
  json operator()(const PfecGpatt& p) const {
    return {{"heading_deg", opt(p.heading_deg)}, {"pitch_deg", opt(p.pitch_deg)}, {"roll_deg", opt(p.roll_deg)}};
  }
  json operator()(const Hrm& h) const {
    return {{"heel_deg", opt(h.heel_deg)}, {"roll_period_s", opt(h.roll_period_s)},
            {"amplitude_port_deg", opt(h.amplitude_port_deg)}, {"amplitude_starboard_deg", opt(h.amplitude_starboard_deg)},
            {"valid", h.valid}, {"peak_port_deg", opt(h.peak_port_deg)}, {"peak_starboard_deg", opt(h.peak_starboard_deg)}};
  }
  json operator()(const Dpt& d) const {
    return {{"depth_below_transducer_m", opt(d.depth_below_transducer_m)}, {"offset_m", opt(d.offset_m)},
            {"range_m", opt(d.range_m)}};
  }
  json operator()(const DepthUnits& d) const {
    const char* ref = d.formatter == "DBS" ? "depth_below_surface_m" : d.formatter == "DBK" ? "depth_below_keel_m"
                                                                                            : "depth_below_transducer_m";
    return {{ref, opt(d.depth_m)}, {"depth_ft", opt(d.depth_ft)}, {"depth_fathoms", opt(d.depth_fathoms)}};
  }
  json operator()(const Alr& a) const {
    return {{"utc_time_of_day_s", opt(a.utc_time_of_day_s)}, {"alarm_id", a.alarm_id}, {"active", a.active},
            {"acknowledged", a.acknowledged}, {"text", a.text}};
  }
  json operator()(const Hbt& h) const {
    return {{"interval_s", opt(h.interval_s)}, {"normal", h.normal}, {"sequence", h.sequence}};
  }
};

json tag_json(const TagBlock& t) {
  json j = json::object();
  if (t.unix_time_s) j["unix_time_s"] = *t.unix_time_s;
  if (!t.source.empty()) j["source"] = std::string(t.source);
  if (!t.destination.empty()) j["destination"] = std::string(t.destination);
  if (!t.group.empty()) j["group"] = std::string(t.group);
  if (t.line_count) j["line_count"] = *t.line_count;
  if (t.relative_time) j["relative_time"] = *t.relative_time;
  if (!t.text.empty()) j["text"] = std::string(t.text);
  return j;
}

/// Reads the input line by line and calls fn(line) for every line that is not blank or a comment.
template <class Fn>
bool for_each_input_line(const std::string& path, Fn&& fn) {
  std::ifstream file;
  std::istream* in = &std::cin;
  if (!path.empty()) {
    file.open(path, std::ios::binary);
    if (!file) {
      std::cerr << "echotwin nmea: cannot open '" << path << "'\n";
      return false;
    }
    in = &file;
  }
  std::string line;
  while (std::getline(*in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    fn(std::string_view(line));
  }
  return true;
}

// The JSON library refuses invalid UTF-8; a refused line may hold any bytes.
std::string printable(std::string_view s) {
  std::string out;
  for (char c : s) out.push_back(static_cast<unsigned char>(c) < 0x80 ? c : '?');
  return out;
}

int run_decode(const NmeaArgs& a) {
  FrameOptions fo;
  fo.allow_missing_checksum = a.allow_missing_checksum;
  const bool ok = for_each_input_line(a.input, [&](std::string_view line) {
    for_each_sentence(line, fo, [&](Result<TaggedSentence>&& r) {
      json j;
      if (!r) {
        j = {{"ok", false}, {"error", parse_error_name(r.error())}, {"line", printable(line)}};
      } else {
        auto d = decode_sentence(r->sentence);
        if (!d) {
          j = {{"ok", false}, {"error", parse_error_name(d.error())}, {"line", printable(line)}};
        } else {
          j = {{"ok", true}, {"talker", std::string(r->sentence.talker)}, {"sentence", std::string(decoded_kind(*d))},
               {"fields", std::visit(Fields{}, *d)}};
          if (r->tag) j["tag"] = tag_json(*r->tag);
        }
      }
      std::cout << j.dump() << '\n';
    });
  });
  return ok ? 0 : 2;
}

json state_json(const core::OwnShipState& st, std::optional<double> t_s) {
  auto v = [](const auto& x) { return x ? json(x->value) : json(nullptr); };
  json j;
  j["t_s"] = opt(t_s);
  j["lat_deg"] = st.position ? json(st.position->value.lat_deg) : json(nullptr);
  j["lon_deg"] = st.position ? json(st.position->value.lon_deg) : json(nullptr);
  j["heading_deg"] = v(st.heading_deg);
  j["sog_kn"] = v(st.sog_kn);
  j["cog_deg"] = v(st.cog_deg);
  j["rot_deg_per_min"] = v(st.rot_deg_per_min);
  j["stw_kn"] = v(st.stw_kn);
  j["roll_deg"] = v(st.roll_deg);
  j["pitch_deg"] = v(st.pitch_deg);
  j["heave_m"] = v(st.heave_m);
  return j;
}

int run_state(const NmeaArgs& a) {
  core::InputsConfig cfg;
  if (!a.scene_path.empty()) {
    try {
      cfg = core::load_scene_file(a.scene_path).inputs;
    } catch (const core::SceneError& e) {
      std::cerr << "echotwin nmea: " << e.what() << "\n";
      return 2;
    }
  }
  core::OwnShipTracker tracker(cfg);
  std::uint64_t accepted = 0;
  std::map<std::string, std::uint64_t> rejected, unknown;
  FrameOptions lenient;
  lenient.allow_missing_checksum = true;
  auto print_state = [&] {
    const auto t = tracker.last_t_s();
    std::cout << state_json(t ? tracker.state_at(*t) : tracker.state(), t).dump() << '\n';
  };
  // A file has no receive times: every line counts as received at 0, so sentences without a time
  // of their own take the time of the last sentence that had one (the estimator's input clock).
  const bool ok = for_each_input_line(a.input, [&](std::string_view line) {
    for_each_sentence(line, lenient, [&](Result<TaggedSentence>&& r) {
      if (!r) {
        ++rejected[std::string(parse_error_name(r.error()))];
        return;
      }
      const auto& s = r->sentence;
      auto d = decode_sentence(s);
      std::string kind = d ? std::string(decoded_kind(*d)) : unknown_kind(s);
      const core::SourceInfo src{{}, r->tag ? r->tag->source : std::string_view{}, s.talker, kind};
      if (!s.had_checksum) {
        const auto* rule = tracker.rule_for(src);
        if (!rule || !rule->allow_missing_checksum) {
          ++rejected["missing_checksum"];
          return;
        }
      }
      if (!d) {
        ++rejected[std::string(parse_error_name(d.error()))];
        if (d.error() == ParseError::unknown_sentence) ++unknown[kind];
        return;
      }
      tracker.observe(observations_of(*d, r->tag ? &*r->tag : nullptr), src, 0.0);
      ++accepted;
      if (a.every) print_state();
    });
  });
  if (!ok) return 2;
  if (!a.every) print_state();
  const auto& c = tracker.counters();
  json summary = {{"accepted", accepted}, {"rejected", rejected}, {"unknown", unknown},
                  {"estimator", {{"taken", c.observations}, {"superseded", c.superseded},
                                 {"time_backwards", c.time_backwards}, {"time_jumps", c.time_jumps}}}};
  std::cout << json{{"summary", summary}}.dump() << '\n';
  return 0;
}

const RegisterCommand reg([](CLI::App& root) {
  auto* nmea = root.add_subcommand("nmea", "NMEA 0183 / IEC 61162-450 input: decode sentences, run the estimator");
  nmea->require_subcommand(1);
  {
    auto args = std::make_shared<NmeaArgs>();
    auto* sub = nmea->add_subcommand("decode", "One JSON object per input line: decoded fields, or why it was refused");
    sub->add_option("--input", args->input, "NMEA log (default: stdin)")->check(CLI::ExistingFile);
    sub->add_flag("--allow-missing-checksum", args->allow_missing_checksum, "Accept sentences without *hh");
    sub->callback([args] {
      const int rc = run_decode(*args);
      if (rc != 0) throw ExitStatus{rc};
    });
  }
  {
    auto args = std::make_shared<NmeaArgs>();
    auto* sub = nmea->add_subcommand("state", "Feed the lines through the own-ship estimator; print its state as JSON");
    sub->add_option("--input", args->input, "NMEA log (default: stdin)")->check(CLI::ExistingFile);
    sub->add_option("--scene", args->scene_path, "Scene whose \"inputs\" configure the estimator")->check(CLI::ExistingFile);
    sub->add_flag("--every", args->every, "Print the state after every accepted sentence");
    sub->callback([args] {
      const int rc = run_state(*args);
      if (rc != 0) throw ExitStatus{rc};
    });
  }
});

}  // namespace

}  // namespace echotwin::cli
