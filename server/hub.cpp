#include "server/hub.hpp"

#include <nlohmann/json.hpp>

#include "protocol/nmea/dbt.hpp"
#include "protocol/nmea/dpt.hpp"

namespace echotwin::server {

namespace {

const char* no_depth_name(core::NoDepthReason r) {
  switch (r) {
    case core::NoDepthReason::none: return nullptr;
    case core::NoDepthReason::no_position: return "no_position";
    case core::NoDepthReason::stale_position: return "stale_position";
    case core::NoDepthReason::no_chart_data: return "no_chart_data";
    case core::NoDepthReason::too_shallow: return "too_shallow";
  }
  return "unknown";
}

template <class T>
nlohmann::json opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

std::string render_depth_sentences(const core::Sounding& s) {
  protocol::Dpt dpt;
  dpt.depth_below_transducer_m = s.depth_below_transducer_m;
  dpt.offset_m = s.dpt_offset_m();
  dpt.range_m = s.range_m;
  return protocol::format_dpt(dpt) + protocol::format_depth_units("SD", "DBT", s.depth_below_transducer_m);
}

std::string render_metrics(const Hub& hub, double now_s) {
  const auto& in = hub.ingest.counters();
  std::string m;
  auto line = [&](const std::string& name, const std::string& labels, double v) {
    m += name;
    if (!labels.empty()) m += "{" + labels + "}";
    m += ' ';
    m += std::to_string(static_cast<long long>(v));
    m += '\n';
  };
  auto help = [&](const char* name, const char* type, const char* text) {
    m += std::string("# HELP ") + name + " " + text + "\n# TYPE " + name + " " + type + "\n";
  };
  help("echotwin_uptime_seconds", "gauge", "Seconds since the daemon started.");
  line("echotwin_uptime_seconds", "", now_s - hub.started_t_s);
  help("echotwin_input_datagrams_total", "counter", "NMEA input datagrams received.");
  line("echotwin_input_datagrams_total", "", static_cast<double>(in.datagrams));
  help("echotwin_input_bytes_total", "counter", "NMEA input bytes received.");
  line("echotwin_input_bytes_total", "", static_cast<double>(in.bytes));
  help("echotwin_input_sentences_accepted_total", "counter", "Input sentences that updated the own-ship state.");
  line("echotwin_input_sentences_accepted_total", "", static_cast<double>(in.accepted));
  help("echotwin_input_rejected_total", "counter", "Input lines or datagrams refused, by reason.");
  for (int i = 0; i < protocol::parse_error_count; ++i) {
    const auto e = static_cast<protocol::ParseError>(i);
    line("echotwin_input_rejected_total", "reason=\"" + std::string(protocol::parse_error_name(e)) + "\"",
         static_cast<double>(in.rejected[static_cast<std::size_t>(i)]));
  }
  help("echotwin_soundings_total", "counter", "Soundings produced.");
  line("echotwin_soundings_total", "", static_cast<double>(hub.out.soundings));
  help("echotwin_clients", "gauge", "Connected clients, by kind.");
  line("echotwin_clients", "kind=\"nmea\"", static_cast<double>(hub.out.nmea_clients));
  help("echotwin_nmea_clients_dropped_total", "counter", "NMEA clients disconnected for not reading.");
  line("echotwin_nmea_clients_dropped_total", "", static_cast<double>(hub.out.nmea_clients_dropped));
  help("echotwin_nmea_sentences_sent_total", "counter", "NMEA sentences written, summed over clients.");
  line("echotwin_nmea_sentences_sent_total", "", static_cast<double>(hub.out.nmea_sentences));
  help("echotwin_nmea_bytes_sent_total", "counter", "NMEA bytes written, summed over clients.");
  line("echotwin_nmea_bytes_sent_total", "", static_cast<double>(hub.out.nmea_bytes));
  help("echotwin_http_requests_total", "counter", "HTTP requests answered.");
  line("echotwin_http_requests_total", "", static_cast<double>(hub.out.http_requests));
  return m;
}

std::string render_state_json(const Hub& hub, double now_s) {
  const auto& st = hub.tracker.state();
  const auto& in = hub.ingest.counters();
  const auto& s = hub.last_sounding;
  nlohmann::json j;
  j["t_s"] = now_s;
  j["scene"] = hub.scene.name;
  j["lat_deg"] = st.position ? nlohmann::json(st.position->value.lat_deg) : nlohmann::json(nullptr);
  j["lon_deg"] = st.position ? nlohmann::json(st.position->value.lon_deg) : nlohmann::json(nullptr);
  j["position_age_s"] = st.position ? nlohmann::json(now_s - st.position->t_s) : nlohmann::json(nullptr);
  j["heading_deg"] = st.heading_deg ? nlohmann::json(st.heading_deg->value) : nlohmann::json(nullptr);
  j["sog_kn"] = st.sog_kn ? nlohmann::json(st.sog_kn->value) : nlohmann::json(nullptr);
  j["cog_deg"] = st.cog_deg ? nlohmann::json(st.cog_deg->value) : nlohmann::json(nullptr);
  nlohmann::json snd;
  snd["t_s"] = s.t_s;
  snd["depth_below_transducer_m"] = opt(s.depth_below_transducer_m);
  snd["depth_below_surface_m"] = opt(s.depth_below_surface_m());
  snd["depth_below_keel_m"] = opt(s.depth_below_keel_m());
  snd["dpt_offset_m"] = s.dpt_offset_m();
  snd["range_m"] = s.range_m;
  snd["sediment"] = s.sediment.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.sediment);
  const char* why = no_depth_name(s.no_depth);
  snd["no_depth"] = why ? nlohmann::json(why) : nlohmann::json(nullptr);
  snd["shallow_alarm"] = s.shallow_alarm;
  j["sounding"] = snd;
  nlohmann::json rej = nlohmann::json::object();
  for (int i = 0; i < protocol::parse_error_count; ++i)
    rej[std::string(protocol::parse_error_name(static_cast<protocol::ParseError>(i)))] = in.rejected[static_cast<std::size_t>(i)];
  j["input"] = {{"datagrams", in.datagrams}, {"bytes", in.bytes}, {"accepted", in.accepted}, {"rejected", rej},
                {"unknown", in.unknown}};
  return j.dump();
}

}  // namespace echotwin::server
