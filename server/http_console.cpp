#include "server/http_console.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cctype>
#include <cstring>
#include <limits>

#include "core/seabed/jackson.hpp"
#include "core/seabed/sediment.hpp"

namespace echotwin::server {

namespace {

static_assert(std::endian::native == std::endian::little, "the frame writer assumes a little-endian host");

template <class T>
void put(std::string& out, std::size_t at, T v) {
  std::memcpy(out.data() + at, &v, sizeof v);
}

float f32_or_nan(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? static_cast<float>(*v) : std::numeric_limits<float>::quiet_NaN();
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::optional<std::string> url_decode(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = hex_digit(s[i + 1]), lo = hex_digit(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out += static_cast<char>(hi * 16 + lo);
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace

std::string encode_console_ping(const core::Ping& ping, const core::Sounding& sounding) {
  const std::size_t n = ping.samples_db.size();
  std::string out(console_ping_header_bytes + 2 * n, '\0');
  std::memcpy(out.data(), console_ping_magic, 4);
  put<std::uint16_t>(out, 4, static_cast<std::uint16_t>(console_ping_header_bytes));
  put<std::uint16_t>(out, 6, console_ping_version);
  put<std::uint64_t>(out, 8, ping.number);
  put<double>(out, 16, ping.t_s);
  put<double>(out, 24, ping.settings.frequency_hz);
  put<float>(out, 32, static_cast<float>(ping.range_start_m));
  put<float>(out, 36, static_cast<float>(ping.range_step_m));
  put<float>(out, 40, static_cast<float>(ping.settings.range_m));
  put<float>(out, 44, static_cast<float>(ping.settings.shift_m));
  put<float>(out, 48, f32_or_nan(sounding.depth_below_transducer_m));
  put<float>(out, 52, static_cast<float>(sounding.transducer_draft_m));
  put<float>(out, 56, static_cast<float>(sounding.keel_below_transducer_m));
  put<float>(out, 60, f32_or_nan(ping.true_depth_below_transducer_m));
  put<float>(out, 64, static_cast<float>(ping.roll_deg));
  put<float>(out, 68, static_cast<float>(ping.pitch_deg));
  put<float>(out, 72, static_cast<float>(ping.heave_m));
  put<std::uint8_t>(out, 76, static_cast<std::uint8_t>(std::clamp(ping.settings.gain, 0, 255)));
  std::uint8_t flags = 0;
  if (sounding.depth_below_transducer_m) flags |= ConsolePingFlags::has_depth;
  if (sounding.shallow_alarm) flags |= ConsolePingFlags::shallow_alarm;
  if (ping.true_depth_below_transducer_m) flags |= ConsolePingFlags::has_true_depth;
  if (sounding.input_gap) flags |= ConsolePingFlags::input_gap;
  put<std::uint8_t>(out, 77, flags);
  put<std::uint8_t>(out, 78, static_cast<std::uint8_t>(ping.fidelity));
  put<std::uint8_t>(out, 79, 0);
  put<std::uint32_t>(out, 80, static_cast<std::uint32_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const float db = ping.samples_db[i];
    const double c = std::isfinite(db) ? std::clamp(std::round(static_cast<double>(db) * 100.0), -32767.0, 32767.0) : -32767.0;
    put<std::int16_t>(out, console_ping_header_bytes + 2 * i, static_cast<std::int16_t>(c));
  }
  return out;
}

std::optional<std::map<std::string, std::string>> parse_query(std::string_view query) {
  std::map<std::string, std::string> out;
  while (!query.empty()) {
    const auto amp = query.find('&');
    const auto item = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    auto key = url_decode(item.substr(0, eq));
    auto value = url_decode(eq == std::string_view::npos ? std::string_view() : item.substr(eq + 1));
    if (!key || !value) return std::nullopt;
    out[*key] = *value;
  }
  return out;
}

bool token_matches(std::string_view token, std::string_view presented) {
  if (token.empty()) return false;
  unsigned diff = static_cast<unsigned>(presented.size() ^ token.size());
  for (std::size_t i = 0; i < presented.size(); ++i)
    diff |= static_cast<unsigned char>(presented[i]) ^ static_cast<unsigned char>(token[i % token.size()]);
  return diff == 0;
}

bool control_allowed(const ControlPolicy& policy, std::string_view presented) {
  return policy.open || token_matches(policy.token, presented);
}

bool is_open_control_address(std::string_view a) { return a == "127.0.0.1" || a == "::1" || a == "localhost"; }

std::string_view access_name(const ControlPolicy& policy) {
  if (policy.open) return "open";
  return policy.token.empty() ? "none" : "token";
}

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// The host part of a Host header value: "[::1]:8080" -> "::1", "a.b:80" -> "a.b".
std::string host_name(std::string_view host) {
  if (!host.empty() && host.front() == '[') {
    const auto end = host.find(']');
    return end == std::string_view::npos ? std::string() : lower(host.substr(1, end - 1));
  }
  return lower(host.substr(0, host.find(':')));
}

bool is_ipv4_literal(std::string_view s) {
  int parts = 0;
  std::size_t i = 0;
  while (i <= s.size()) {
    std::size_t j = i;
    while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
    if (j == i || j - i > 3 || std::stoi(std::string(s.substr(i, j - i))) > 255) return false;
    ++parts;
    if (j == s.size()) break;
    if (s[j] != '.') return false;
    i = j + 1;
  }
  return parts == 4;
}

bool is_ipv6_literal(std::string_view s) {
  if (s.find(':') == std::string_view::npos) return false;
  for (char c : s)
    if (!std::isxdigit(static_cast<unsigned char>(c)) && c != ':' && c != '.') return false;
  return true;
}

}  // namespace

bool host_allowed(const OriginPolicy& policy, std::string_view host) {
  const bool bracketed = !host.empty() && host.front() == '[';
  const std::string name = host_name(host);
  if (name.empty()) return false;
  if (bracketed ? is_ipv6_literal(name) : is_ipv4_literal(name)) return true;
  if (name == "localhost") return true;
  for (const auto& h : policy.allowed_hosts)
    if (lower(h) == name) return true;
  return false;
}

RequestOrigin classify_origin(const OriginPolicy& policy, std::string_view origin, std::string_view host) {
  if (origin.empty()) return RequestOrigin::none;
  const std::string o = lower(origin);
  const std::string h = lower(host);
  if (!h.empty() && (o == "http://" + h || o == "https://" + h)) return RequestOrigin::same;
  for (const auto& a : policy.allowed_origins)
    if (lower(a) == o) return RequestOrigin::allowed;
  return RequestOrigin::foreign;
}

bool is_json_content_type(std::string_view ct) {
  const std::string t = lower(ct.substr(0, ct.find(';')));
  std::size_t b = 0, e = t.size();
  while (b < e && t[b] == ' ') ++b;
  while (e > b && t[e - 1] == ' ') --e;
  return t.substr(b, e - b) == "application/json";
}

double TokenGuard::locked_for_s(const std::string& address, double now_s) const {
  auto it = entries_.find(address);
  if (it == entries_.end()) return 0.0;
  return std::max(0.0, it->second.locked_until_s - now_s);
}

void TokenGuard::failed(const std::string& address, double now_s) {
  ++failures_total;
  if (entries_.size() >= max_addresses && !entries_.count(address)) {
    // Forget the addresses quiet longest (whose locks have long run out) first; bounded memory
    // even when a neighbour cycles through many source addresses.
    auto oldest = entries_.begin();
    for (auto it = entries_.begin(); it != entries_.end(); ++it)
      if (it->second.last_s < oldest->second.last_s) oldest = it;
    entries_.erase(oldest);
  }
  Entry& e = entries_[address];
  // An address quiet for longer than the longest lock starts afresh.
  if (e.failures > 0 && now_s - e.last_s > 2 * max_lock_s) e = Entry{};
  ++e.failures;
  e.last_s = now_s;
  if (e.failures >= free_failures) {
    const double lock = std::min(max_lock_s, first_lock_s * std::pow(2.0, static_cast<double>(e.failures - free_failures)));
    e.locked_until_s = now_s + lock;
    ++lockouts;
  }
}

void TokenGuard::succeeded(const std::string& address) { entries_.erase(address); }

TokenGuard::Check TokenGuard::check(const std::string& address, std::string_view token, std::string_view presented,
                                    double now_s) {
  if (locked_for_s(address, now_s) > 0.0) {
    ++refused_locked;
    return Check::locked;
  }
  if (token_matches(token, presented)) {
    succeeded(address);
    return Check::ok;
  }
  failed(address, now_s);
  return Check::wrong;
}

std::optional<nlohmann::json> backscatter_curves_json(double frequency_hz) {
  if (!std::isfinite(frequency_hz) || core::check_frequency_hz(frequency_hz)) return std::nullopt;
  // The seed's Fig. 8 spans 0-90 deg; 0.5 deg steps draw smooth curves at 181 points per sediment.
  nlohmann::json angles = nlohmann::json::array();
  for (int i = 1; i <= 180; ++i) angles.push_back(i * 0.5);
  nlohmann::json seds = nlohmann::json::array();
  for (const auto& s : core::seed_sediments()) {
    auto m = core::JacksonModel::create(s.params, frequency_hz);
    if (!m) continue;
    nlohmann::json sb = nlohmann::json::array();
    for (int i = 1; i <= 180; ++i) {
      const double v = m.value().sb_db(i * 0.5);
      sb.push_back(std::round(v * 100.0) / 100.0);
    }
    seds.push_back({{"name", s.name}, {"sb_db", std::move(sb)}});
  }
  return nlohmann::json{{"frequency_hz", frequency_hz}, {"grazing_deg", std::move(angles)}, {"sediments", std::move(seds)}};
}

nlohmann::json scene_summary_json(const core::Scene& scene, const std::string& label) {
  nlohmann::json charts = nlohmann::json::array();
  for (const auto& c : scene.charts) {
    nlohmann::json j{{"kind", c.kind}};
    if (!c.path.empty()) j["path"] = c.path;
    if (!c.sediment.empty()) j["sediment"] = c.sediment;
    charts.push_back(std::move(j));
  }
  nlohmann::json route = nlohmann::json::array();
  for (const auto& w : scene.route.waypoints) route.push_back({w.lat_deg, w.lon_deg});
  const auto& d = scene.device;
  return {
      {"name", scene.name},
      {"source", label},
      {"ship", {{"name", scene.ship.name}, {"keel_draft_m", scene.ship.keel_draft_m}}},
      {"transducer",
       {{"draft_m", scene.transducer.draft_m},
        {"frequencies_hz", scene.transducer.frequencies_hz},
        {"beam_width_deg", scene.transducer.beam_width_deg},
        {"lever_arm_m",
         {{"fwd_m", scene.transducer.lever_arm_m.fwd_m}, {"stbd_m", scene.transducer.lever_arm_m.stbd_m}}}}},
      {"charts", std::move(charts)},
      {"device",
       {{"range_scales_m", d.range_scales_m},
        {"alarm_depth_m", d.alarm_depth_m},
        {"sound_speed_mps", d.sound_speed_mps},
        {"max_ping_rate_hz", d.max_ping_rate_hz},
        {"history_s", d.history_s},
        {"zoom_span_m", d.zoom_span_m},
        {"samples_per_ping", d.samples_per_ping}}},
      {"route", {{"speed_kn", scene.route.speed_kn}, {"loop", scene.route.loop}, {"waypoints", std::move(route)}}},
  };
}

nlohmann::json display_json(const DisplaySettings& d) {
  return {{"palette", d.palette}, {"brightness", d.brightness}, {"depth_reference", d.depth_reference}};
}

std::optional<std::string> take_display_keys(nlohmann::json& patch, DisplaySettings& d) {
  if (!patch.is_object()) return std::string("settings must be a JSON object");
  DisplaySettings next = d;
  if (auto it = patch.find("palette"); it != patch.end()) {
    if (!it->is_string() || (*it != "fe800" && *it != "ek500")) return std::string("/palette: must be \"fe800\" or \"ek500\"");
    next.palette = it->get<std::string>();
    patch.erase(it);
  }
  if (auto it = patch.find("brightness"); it != patch.end()) {
    if (!it->is_string() || (*it != "day" && *it != "dusk" && *it != "night"))
      return std::string("/brightness: must be \"day\", \"dusk\" or \"night\"");
    next.brightness = it->get<std::string>();
    patch.erase(it);
  }
  if (auto it = patch.find("depth_reference"); it != patch.end()) {
    if (!it->is_string() || (*it != "transducer" && *it != "keel" && *it != "surface"))
      return std::string("/depth_reference: must be \"transducer\", \"keel\" or \"surface\"");
    next.depth_reference = it->get<std::string>();
    patch.erase(it);
  }
  d = next;
  return std::nullopt;
}

}  // namespace echotwin::server
