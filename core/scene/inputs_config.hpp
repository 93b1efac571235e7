#pragma once
// The scene's "inputs" object: how the own-ship estimator treats its sources (DESIGN §5.4, §6).
//
//   "inputs": {
//     "stale_after_s": 5.0,          a quantity not heard of for this long is stale
//     "max_extrapolation_s": 2.0,    dead reckoning past the last sample stops after this
//     "max_time_jump_s": 300.0,      a sentence time this far from the last one restarts the track
//     "gap_after_s": 10.0,           no input at all for this long is a gap: blank, flagged pings
//     "attitude_stale_after_s": 3.0, roll, pitch, heave not heard of for this long read as level
//     "plausibility": {...},         limits past which a sentence is refused (PlausibilityLimits)
//     "sources": [                   first matching rule wins; every given match key must match
//       {"sender": "10.0.0.5", "tag_source": "HE0002", "talker": "HE", "sentence": "PSXN23",
//        "priority": 10, "roll_sign": -1, "pitch_sign": 1, "heave_sign": 1,
//        "allow_missing_checksum": false,
//        "plausibility": {"max_roll_deg": 30}}   this source's own limits; keys not given keep
//     ]                                           the scene-wide "plausibility" values
//   }

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace echotwin::core {

/// What a sensor can physically report (issue 18 item 5; docs/scene.md "Plausibility"). A
/// sentence with any value outside these is refused whole and counted as `implausible`; dead
/// reckoning never runs faster than max_speed_kn.
struct PlausibilityLimits {
  /// SOG and STW. The fastest ships in service (fast ferries, patrol craft) make about 50 kn;
  /// 102 kn is the record of any boat on water (Spirit of Australia, 1978).
  double max_speed_kn = 102.0;
  /// ROT. A ship at full rudder turns at a few hundred deg/min at most (small craft); IEC 61162-1
  /// ROT fields above 720 deg/min (two turns a minute) are a sensor fault.
  double max_rot_deg_per_min = 720.0;
  /// |roll|. A ship rolled past 90 deg has capsized; the motion sensors we read report +-90.
  double max_roll_deg = 90.0;
  /// |pitch|. Past 45 deg a ship is going down by the bow or stern.
  double max_pitch_deg = 45.0;
  /// |heave|. The highest waves measured are about 30 m crest to trough (heave amplitude 15 m).
  double max_heave_m = 15.0;
  /// A real depth (DPT, DBT, DBS, DBK): the deepest ocean is 10 994 m (Challenger Deep).
  double max_depth_m = 11000.0;
  /// A sentence's own time (TAG c:, ZDA, RMC's date) ahead of the receive clock by more than
  /// this: no sensor sends from the future; a day covers a mis-set time zone on the receiving PC.
  double max_future_s = 86400.0;
  /// ...or behind it by more than this; 0 = no limit (the default: logs are replayed live with
  /// their own, old times).
  double max_past_s = 0.0;
  friend bool operator==(const PlausibilityLimits&, const PlausibilityLimits&) = default;
};

struct SourceRule {
  // Match keys; empty matches anything.
  std::string sender;      ///< sender IP address ("127.0.0.1")
  std::string tag_source;  ///< TAG block s: ("SD0001")
  std::string talker;      ///< talker ("HE"; "P" for proprietary sentences)
  std::string sentence;    ///< decoded kind ("HDT", "PSXN23", "PASHR", "XDR", ...)
  // Effects.
  int priority = 0;        ///< higher wins when two sources send the same quantity
  double roll_sign = 1.0;  ///< +1 or -1: multiplies roll (ours: + starboard down)
  double pitch_sign = 1.0; ///< +1 or -1: multiplies pitch (ours: + bow up)
  double heave_sign = 1.0; ///< +1 or -1: multiplies heave (ours: + up)
  bool allow_missing_checksum = false;
  /// The limits for this source's sentences (issue 18 item 5: "configurable per source"): the
  /// scene-wide InputsConfig::plausibility with the rule's own "plausibility" keys over it. A
  /// motion sensor on a small craft may roll further than the scene allows others; a GNSS known to
  /// report junk speeds may be held to the ship's real top speed. Absent: the scene-wide limits.
  std::optional<PlausibilityLimits> plausibility;
  friend bool operator==(const SourceRule&, const SourceRule&) = default;
};

struct InputsConfig {
  double stale_after_s = 5.0;
  double max_extrapolation_s = 2.0;
  double max_time_jump_s = 300.0;
  /// No sentence received for this long (s) is an input gap (the link from a live ship): pings in
  /// it are blank and flagged, the logbook marks its rows (server/pipeline.cpp).
  double gap_after_s = 10.0;
  /// Attitude (roll, pitch, heave) ages out like position, but sooner: it changes in seconds, and
  /// one stale roll of 40 deg would blank the depth for as long as no new sample came. Past this,
  /// state_at gives the ship level (0) and flags it stale, so no ping uses it.
  double attitude_stale_after_s = 3.0;
  PlausibilityLimits plausibility;
  std::vector<SourceRule> sources;
  friend bool operator==(const InputsConfig&, const InputsConfig&) = default;
};

class JsonReader;
/// Parses the "inputs" object strictly (unknown keys are errors naming file and JSON pointer).
InputsConfig parse_inputs_config(JsonReader r);

}  // namespace echotwin::core
