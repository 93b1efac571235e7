#pragma once
// Instructor faults of the simulated sounder, one implementation for every way in: the DDS bus's
// instructor commands (server/bus/adapter.cpp) and HTTP POST /api/faults (server/http_server.cpp,
// the /api/settings control rules). Each fault is named, takes JSON arguments, is refused whole
// with a reason or applied whole, and is logged (spdlog, and the logbook's `faults` column).
//
//   transducer_failure {"failed": bool}        transmission off: no pings, depth fields blank
//   sound_speed_error  {"error_mps": -200..200} the device's sound speed set off the water's
//   interference       {"on": bool, ...}       another ship's sounder (scene "interference" keys)
//   frozen_depth       {"on": bool}            the depth holds the value it had when frozen
//   depth_offset       {"offset_m": -100..100} every depth reads this much deeper (+) or shallower
//   depth_spikes       {"probability": 0..1, "size_m": 0..1000}  that share of pings reads size_m
//                                                shallower (a false echo above the bottom)
//   lost_bottom        {"on": bool}            no bottom found: depth fields blank, no_bottom
//   clear              {}                      every fault above back to normal
//
// The sounding faults (frozen, offset, spikes, lost bottom) act on the sounding a ping produced
// (server/pipeline.cpp report_ping, with the faults in force at the ping time), so NMEA, the
// echogram's depth, the console, the real-versus-twin residual and the logbook all show the same
// faulted depth.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace echotwin::core {
struct Sounding;
}

namespace echotwin::server {

struct Hub;

/// The sounding faults in force on one ship (Hub::faults).
struct SounderFaults {
  bool frozen = false;
  std::optional<double> frozen_depth_below_transducer_m;  ///< the depth it froze at (none: blank)
  double offset_m = 0.0;
  double spike_probability = 0.0;
  double spike_m = 0.0;
  bool lost_bottom = false;
  bool transducer_failed = false;       ///< for the log; the effect is ping_enabled off
  std::optional<double> sound_speed_error_mps;  ///< for the log; the effect is the device's c
  std::optional<double> sound_speed_setting_mps;  ///< the device's own setting while the error holds, restored after
  bool interference = false;            ///< for the log; the effect is the engine's phenomena
  std::uint64_t spikes = 0;             ///< pings spiked so far
  friend bool operator==(const SounderFaults&, const SounderFaults&) = default;

  /// The names of the faults in force joined by '+' ("" when none): the logbook's column.
  std::string active() const;
};

struct FaultOutcome {
  bool ok = false;
  std::string error;  ///< why it was refused ("/offset_m: must be a number")
  std::string note;   ///< what was done, for the log and the caller
};

/// Applies one named fault to the ship, all or nothing.
FaultOutcome apply_fault(Hub& hub, std::string_view fault, const nlohmann::json& args);

/// The faults in force as JSON (GET /api/faults, /api/state "faults").
nlohmann::json faults_json(const SounderFaults& f);

/// GET /api/faults (faults_json) or POST {"fault": NAME, "args": {...}} (apply_fault): the HTTP
/// status and JSON body. The caller has applied the control rules of PUT /api/settings to a POST.
struct FaultsHttpAnswer {
  int status = 200;
  std::string body;
};
FaultsHttpAnswer faults_http(Hub& hub, bool get, const std::string& request_body);

/// Applies the sounding faults to one ping's sounding (ping_number seeds the spikes, so a replay
/// spikes the same pings).
void apply_sounding_faults(SounderFaults& f, core::Sounding& s, std::uint64_t ping_number);

}  // namespace echotwin::server
