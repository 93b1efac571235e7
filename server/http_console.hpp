#pragma once
// The console side of the HTTP server as pure functions (no sockets), so unit tests reach them:
// the binary ping frame of /ws (docs/protocol.md "Console WebSocket"), query strings, the control
// access rule (DESIGN §6), the backscatter curves of /api/backscatter and the scene summary.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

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

/// Who may change settings (DESIGN §6, issue 7 item 4): on a loopback address (127.0.0.1, ::1)
/// anyone; bound to any other address only a client presenting the configured token (hub.hpp
/// control_token); with no token configured, nobody. Viewing never needs the token. The same rule
/// as the echogram port (server/echogram.cpp).
struct ControlPolicy {
  bool open = false;   ///< bound to a loopback address: control for everyone
  std::string token;   ///< required elsewhere; empty = control refused to all
};
/// Compares in time independent of where the strings differ.
bool control_allowed(const ControlPolicy& policy, std::string_view presented_token);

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
