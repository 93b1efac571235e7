#pragma once
// The scene's "inputs" object: how the own-ship estimator treats its sources (DESIGN §5.4, §6).
//
//   "inputs": {
//     "stale_after_s": 5.0,          a quantity not heard of for this long is stale
//     "max_extrapolation_s": 2.0,    dead reckoning past the last sample stops after this
//     "max_time_jump_s": 300.0,      a sentence time this far from the last one restarts the track
//     "gap_after_s": 10.0,           no input at all for this long is a gap: blank, flagged pings
//     "sources": [                   first matching rule wins; every given match key must match
//       {"sender": "10.0.0.5", "tag_source": "HE0002", "talker": "HE", "sentence": "PSXN23",
//        "priority": 10, "roll_sign": -1, "pitch_sign": 1, "heave_sign": 1,
//        "allow_missing_checksum": false}
//     ]
//   }

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace echotwin::core {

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
  friend bool operator==(const SourceRule&, const SourceRule&) = default;
};

struct InputsConfig {
  double stale_after_s = 5.0;
  double max_extrapolation_s = 2.0;
  double max_time_jump_s = 300.0;
  /// No sentence received for this long (s) is an input gap (the link from a live ship): pings in
  /// it are blank and flagged, the logbook marks its rows (server/pipeline.cpp).
  double gap_after_s = 10.0;
  std::vector<SourceRule> sources;
  friend bool operator==(const InputsConfig&, const InputsConfig&) = default;
};

class JsonReader;
/// Parses the "inputs" object strictly (unknown keys are errors naming file and JSON pointer).
InputsConfig parse_inputs_config(JsonReader r);

}  // namespace echotwin::core
