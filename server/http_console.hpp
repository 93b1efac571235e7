#pragma once
// The console side of the HTTP server as pure functions (no sockets), so unit tests reach them:
// the binary ping frame of /ws (docs/protocol.md "Console WebSocket"), query strings, the control
// access rule (DESIGN §6), the backscatter curves of /api/backscatter and the scene summary.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/echo/ping.hpp"
#include "core/scene/scene.hpp"
#include "core/sounder/sounding.hpp"

namespace echotwin::server {

/// First four bytes of every binary /ws frame: "ETP1".
inline constexpr char console_ping_magic[4] = {'E', 'T', 'P', '1'};
inline constexpr std::uint16_t console_ping_version = 1;
/// Bytes before the first sample; the samples (i16, 0.01 dB) start here.
inline constexpr std::size_t console_ping_header_bytes = 84;

/// Flags byte (offset 77) of a ping frame.
enum ConsolePingFlags : std::uint8_t { has_depth = 1, shallow_alarm = 2, has_true_depth = 4, input_gap = 8 };

/// One ping as a binary /ws frame, little-endian: header (docs/protocol.md) then the samples as
/// signed 16-bit hundredths of a dB, clamped to +-327.67 dB.
std::string encode_console_ping(const core::Ping& ping, const core::Sounding& sounding);

/// "a=1&b=x%20y" -> {a: "1", b: "x y"}; '+' is a space. nullopt on a bad %-escape.
std::optional<std::map<std::string, std::string>> parse_query(std::string_view query);

/// Who may change settings (DESIGN §6, issue 7 item 4, issue 18 item 1): on a server bound to
/// 127.0.0.1 or ::1 exactly, a client from the console's own origin (or no browser at all) without
/// the token; bound to any other address (127.0.0.2 and 0.0.0.0 included) only a client presenting
/// the configured token (hub.hpp control_token); with no token configured there, nobody: the server
/// is view-only (access "none", logged at start). Viewing never needs the token. The same rule as
/// the echogram port (server/echogram.cpp).
struct ControlPolicy {
  bool open = false;   ///< bound to 127.0.0.1 or ::1: control for the console's own origin
  std::string token;   ///< required elsewhere; empty = control refused to all
};
/// Compares in time independent of where the strings differ.
bool control_allowed(const ControlPolicy& policy, std::string_view presented_token);
/// A bound address that opens control without the token: 127.0.0.1 or ::1, not the rest of
/// 127/8 (DESIGN §6 names the two; another loopback address is usually an alias someone set up to
/// share, and a neighbour's container may reach it).
bool is_open_control_address(std::string_view address);
/// "open", "token" or "none" (view-only: bound elsewhere and no token configured), as /api/state,
/// the console's hello and the start-up log say it.
std::string_view access_name(const ControlPolicy& policy);
/// True when presented matches the token (constant time); false for an empty token.
bool token_matches(std::string_view token, std::string_view presented);

/// Where a browser request may come from (issue 18 item 1; docs/operations.md "Where requests
/// come from"): config "http_allowed_hosts" and "http_allowed_origins".
struct OriginPolicy {
  /// Host names besides IP literals and "localhost" (e.g. "bridge-pc.local"): a page on another
  /// name that resolves to us (DNS rebinding) is refused by its Host header.
  std::vector<std::string> allowed_hosts;
  /// Origins besides the console's own ("https://ecdis.example:8443"): may view and, with the
  /// token, control; they get CORS answers. Never "*".
  std::vector<std::string> allowed_origins;
};
/// The Host header names us: an IP literal (v4, or v6 in brackets; a name that resolves cannot be
/// rebound if it is not a name), "localhost", or one of allowed_hosts (case-insensitive); any port.
bool host_allowed(const OriginPolicy& policy, std::string_view host);
enum class RequestOrigin {
  none,     ///< no Origin header: not a browser page (curl, scripts, other clients)
  same,     ///< the console's own: http://HOST or https://HOST of the request's Host header
  allowed,  ///< in allowed_origins
  foreign,  ///< anything else, "null" included
};
RequestOrigin classify_origin(const OriginPolicy& policy, std::string_view origin, std::string_view host);
/// application/json (any case, parameters such as charset allowed): what a JSON body must say, so
/// that a cross-site "simple" request (text/plain, form types: no CORS preflight) is never read.
bool is_json_content_type(std::string_view content_type);

/// Back-off on wrong tokens (issue 18 item 3), per client address and shared by every port that
/// takes the token. The first wrong tokens from an address are free (a typo); from the
/// free_failures-th on, each one locks the address out for twice as long as the last, from
/// first_lock_s up to max_lock_s; during a lock-out no token is even compared (the right one is
/// refused too: a guesser learns nothing). A right token clears the address. Bounded memory.
class TokenGuard {
 public:
  static constexpr unsigned free_failures = 3;
  static constexpr double first_lock_s = 1.0;
  static constexpr double max_lock_s = 60.0;
  static constexpr std::size_t max_addresses = 4096;
  /// Seconds the address is still locked out at now_s, or 0.
  double locked_for_s(const std::string& address, double now_s) const;
  void failed(const std::string& address, double now_s);
  void succeeded(const std::string& address);
  enum class Check { ok, wrong, locked };
  /// One attempt: locked (not compared), else compared with token_matches and recorded.
  Check check(const std::string& address, std::string_view token, std::string_view presented, double now_s);
  std::uint64_t failures_total = 0;  ///< wrong tokens presented
  std::uint64_t refused_locked = 0;  ///< attempts refused unchecked during a lock-out
  std::uint64_t lockouts = 0;        ///< lock-outs begun
 private:
  struct Entry {
    unsigned failures = 0;
    double locked_until_s = 0.0;
    double last_s = 0.0;
  };
  std::map<std::string, Entry> entries_;
};
/// A connection that presents this many wrong tokens is closed (on top of the address back-off).
inline constexpr unsigned max_wrong_tokens_per_connection = 3;

/// S_b against grazing angle for the seed's eight sediments (its Fig. 8) at one frequency:
/// {"frequency_hz", "grazing_deg": [...], "sediments": [{"name", "sb_db": [...]}]}.
/// nullopt when the frequency is outside the model's range.
std::optional<nlohmann::json> backscatter_curves_json(double frequency_hz);

/// What the console's scene page shows: name, ship and transducer geometry, charts, device, route.
nlohmann::json scene_summary_json(const core::Scene& scene, const std::string& label);

/// Console-only display settings, shared by every console of one ship: palette and brightness.
struct DisplaySettings {
  std::string palette = "fe800";  ///< "fe800" or "ek500"
  std::string brightness = "day"; ///< "day", "dusk" or "night"
  /// What the digital depth is measured from: "transducer", "keel" or "surface" (docs/console.md).
  std::string depth_reference = "transducer";
  friend bool operator==(const DisplaySettings&, const DisplaySettings&) = default;
};
nlohmann::json display_json(const DisplaySettings& d);
/// Takes "palette", "brightness" and "depth_reference" out of patch into d (all or nothing); error names the key.
std::optional<std::string> take_display_keys(nlohmann::json& patch, DisplaySettings& d);

}  // namespace echotwin::server
