#pragma once
// Signed instructor commands on the DDS bus (issue 18 item 2). The Debian build of Cyclone DDS
// ships no DDS Security plugins, so the bus itself authenticates nobody: any participant of the
// domain and partition can write echotwin/InstructorCommand. A daemon therefore applies a command
// only when it carries the HMAC-SHA256 (RFC 2104, FIPS 180-4) of its fields keyed with the
// daemon's control token: whoever holds the token (an instructor station configured with it) may
// command; a neighbour on the LAN who sees the traffic learns no token and cannot sign another
// command, and a recorded command replayed later is refused by its time (and a repeat within the
// window is answered again, never applied twice, by its command number).
//
// The signed text is, with "\n" between the fields:
//   echotwin-bus-command/1, ship_id, command_number (decimal), t_s (printf "%.3f"), command, args_json

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace echotwin::bus {

/// How far a command's t_s may be from the receiver's clock (s), either way.
inline constexpr double command_max_age_s = 30.0;

/// The text the HMAC covers.
std::string command_signing_text(std::string_view ship_id, std::uint64_t command_number, double t_s,
                                 std::string_view command, std::string_view args_json);
/// Lower-case hex HMAC-SHA256 of text with key.
std::string hmac_sha256_hex(std::string_view key, std::string_view text);
/// The auth field a sender puts in a command.
std::string sign_command(std::string_view token, std::string_view ship_id, std::uint64_t command_number, double t_s,
                         std::string_view command, std::string_view args_json);

/// Why a received command is refused, or "" when it may be applied. token empty: no command is
/// accepted (the daemon has no control token to check against).
std::string command_refusal(std::string_view token, std::string_view ship_id, std::uint64_t command_number, double t_s,
                            std::string_view command, std::string_view args_json, std::string_view auth, double now_s);

// Own-ship states on the bus (echotwin/OwnShipState) move the ship as much as any sensor does, so a
// daemon with a control token takes only signed ones too: `auth` is the HMAC-SHA256 keyed with the
// token of, with "\n" between the fields:
//   echotwin-bus-state/1, ship_id, source_id, then t_s, lat_deg, lon_deg, heading_deg, sog_kn,
//   cog_deg, rot_deg_per_min, stw_kn, roll_deg, pitch_deg, heave_m each as printf "%.17g" (exact
//   for a double, so sender and receiver print the same text), "nan" for a field not given,
// and t_s must be given and within command_max_age_s of the daemon's clock (a recorded state
// replayed later would move the ship back to where it was). A daemon without a token takes
// unsigned states as before (docs/operations.md "Threat model": the exercise network is then the
// only guard).

/// The state's numbers in IDL order: t_s, lat_deg, lon_deg, heading_deg, sog_kn, cog_deg,
/// rot_deg_per_min, stw_kn, roll_deg, pitch_deg, heave_m.
using StateFields = std::array<double, 11>;

std::string state_signing_text(std::string_view ship_id, std::string_view source_id, const StateFields& fields);
/// The auth field a sender puts in an own-ship state.
std::string sign_state(std::string_view token, std::string_view ship_id, std::string_view source_id,
                       const StateFields& fields);
/// Why a received own-ship state is refused, or "" when it may be fed. token empty: "" (unsigned
/// states are taken; the daemon has nothing to check against).
std::string state_refusal(std::string_view token, std::string_view ship_id, std::string_view source_id,
                          const StateFields& fields, std::string_view auth, double now_s);

}  // namespace echotwin::bus
