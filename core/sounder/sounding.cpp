#include "core/sounder/sounding.hpp"

namespace echotwin::core {

namespace {
// Below this the transmit pulse and the bottom echo overlap, and a navigational sounder shows no
// depth. Our choice: IMO MSC.74(69) Annex 4 only requires clearances from 2 m to be measured.
constexpr double min_depth_below_transducer_m = 0.3;
}  // namespace

Sounding sound(const OwnShipState& state, const DepthSource& chart, const Scene& scene, double now_s) {
  Sounding s;
  s.t_s = now_s;
  s.transducer_draft_m = scene.transducer.draft_m;
  s.keel_below_transducer_m = scene.ship.keel_draft_m - scene.transducer.draft_m;
  s.range_m = scene.device.range_m;
  s.offset_ref = scene.device.dpt_offset;

  if (!state.position) {
    s.no_depth = NoDepthReason::no_position;
    return s;
  }
  s.position = state.position->value;
  if (now_s - state.position->t_s > scene.device.input_timeout_s) {
    s.no_depth = NoDepthReason::stale_position;
    return s;
  }
  const auto sample = chart.sample(state.position->value);
  if (!sample) {
    s.no_depth = NoDepthReason::no_chart_data;
    return s;
  }
  s.sediment = sample->sediment;
  const double d = sample->depth_below_chart_datum_m - scene.transducer.draft_m;
  if (d < min_depth_below_transducer_m) {
    s.no_depth = NoDepthReason::too_shallow;
    return s;
  }
  s.depth_below_transducer_m = d;
  s.shallow_alarm = d < scene.device.alarm_depth_m;
  return s;
}

}  // namespace echotwin::core
