#pragma once
// The sounder's answer for one moment: depth below the transducer (or none) and the offsets that
// turn it into depth below the surface and below the keel.

#include <optional>
#include <string>

#include "core/chart/depth_source.hpp"
#include "core/detection/bottom_detector.hpp"
#include "core/scene/scene.hpp"
#include "core/ship/own_ship.hpp"

namespace echotwin::core {

/// Why a sounding has no depth.
/// no_bottom: an echo engine ran and bottom detection found no bottom in the ping.
enum class NoDepthReason { none, no_position, stale_position, no_chart_data, too_shallow, no_bottom };

struct Sounding {
  double t_s = 0.0;
  std::optional<double> depth_below_transducer_m;
  double transducer_draft_m = 0.0;       ///< transducer below the waterline (m)
  double keel_below_transducer_m = 0.0;  ///< keel below the transducer face (m), >= 0
  double range_m = 0.0;                  ///< range scale in use (m)
  DptOffsetRef offset_ref = DptOffsetRef::keel;
  std::optional<GeoPoint> position;
  std::string sediment;
  NoDepthReason no_depth = NoDepthReason::none;
  bool shallow_alarm = false;
  /// The echo showed no bottom this ping (detection found none); the depth is empty.
  bool no_bottom = false;
  /// The ping fell in an input gap (no input for longer than the scene's inputs.gap_after_s): the
  /// depth is empty and the echogram marks the ping, so the gap is shown, not papered over.
  bool input_gap = false;
  /// The depth is bottom detection's leading edge on the ping's samples (false: the chart's).
  bool detected = false;
  double confidence = 0.0;  ///< detection's confidence 0..1 (0 without detection)
  friend bool operator==(const Sounding&, const Sounding&) = default;

  std::optional<double> depth_below_surface_m() const {
    if (!depth_below_transducer_m) return std::nullopt;
    return *depth_below_transducer_m + transducer_draft_m;
  }
  std::optional<double> depth_below_keel_m() const {
    if (!depth_below_transducer_m) return std::nullopt;
    return *depth_below_transducer_m - keel_below_transducer_m;
  }
  /// DPT field 2: + transducer to waterline, - transducer to keel (IEC 61162-1).
  double dpt_offset_m() const { return offset_ref == DptOffsetRef::keel ? -keel_below_transducer_m : transducer_draft_m; }
};

/// The depth under the transducer at now_s: chart depth below datum minus the transducer draft.
/// No depth when the position is missing or older than the scene's input timeout, when no chart
/// covers the position, or when the water under the transducer is shallower than a sounder can see.
/// The chart is read at the transducer (the scene's lever arm from the position reference point,
/// turned by heading, roll and pitch); water_level_m (tide above chart datum) adds to the depth.
Sounding sound(const OwnShipState& state, const DepthSource& chart, const Scene& scene, double now_s,
               double water_level_m = 0.0);
/// The sounding of a ping an echo engine produced samples for: the chart's answer at the ping
/// (position, offsets, sediment, and why there is no depth: no or stale position) with its depth
/// replaced by detection's leading edge, measured with the device's sound-speed setting (so it
/// differs from the chart by the sound-speed error, slope and heave, as a real sounder's does).
/// No bottom detected, or no valid position: the depth is empty (no_bottom when the position was
/// fine). The shallow alarm follows the detected depth.
Sounding detected_sounding(Sounding chart_answer, const Detection& detection, double alarm_depth_m);
class ChartStack;
/// As above with the stack's own water level (the scene's tide) at now_s.
Sounding sound(const OwnShipState& state, const ChartStack& chart, const Scene& scene, double now_s);

}  // namespace echotwin::core
