#include "core/echo/scene_echo.hpp"

#include <stdexcept>

#include "core/geo/local_frame.hpp"
#include "core/seabed/sediment.hpp"

namespace echotwin::core {

EchoSetup scene_echo_setup(const DepthSource& charts, std::vector<ChannelSettings> channels, std::uint64_t seed) {
  EchoSetup setup;
  setup.channels = std::move(channels);
  setup.sediments = charts.sediments();
  setup.point_targets = charts.point_targets();
  setup.seed = seed;
  return setup;
}

EchoEngine make_scene_engine(const EchoConfig& config, const DepthSource& charts, std::vector<ChannelSettings> channels,
                             std::uint64_t seed) {
  return EchoEngine::create(config, scene_echo_setup(charts, std::move(channels), seed));
}

TransducerPlace transducer_place(const ShipPose& pose, const TransducerConfig& transducer) {
  const auto tp = transducer_position(pose.reference, pose.heading_deg.value_or(0.0), transducer.lever_arm_m,
                                      pose.roll_deg, pose.pitch_deg);
  return {pose.heading_deg ? tp.point : pose.reference, transducer.draft_m - pose.heave_m - tp.rise_m};
}

PingInput scene_ping_input(const Scene& scene, const ChartStack& charts, const ShipPose& pose, double t_s,
                           bool read_chart) {
  PingInput in;
  in.t_s = t_s;
  in.roll_deg = pose.roll_deg;
  in.pitch_deg = pose.pitch_deg;
  in.heave_m = pose.heave_m;
  in.heading_deg = pose.heading_deg.value_or(0.0);
  in.speed_mps = pose.speed_mps;
  in.water = scene.echo.water_properties();  // the true sound speed the echo travels at
  in.water_level_m = charts.water_level_m(t_s);
  const TransducerPlace place = transducer_place(pose, scene.transducer);
  in.transducer = place.position;
  in.transducer_depth_m = place.depth_below_surface_m;
  if (!read_chart) return in;
  if (const auto s = charts.sample(in.transducer)) {
    in.seabed_depth_below_surface_m = s->depth_below_chart_datum_m + in.water_level_m;
    in.slope_deg = s->slope_deg;
    in.slope_azimuth_deg = s->slope_azimuth_deg;
    in.sediment = s->sediment;
  }
  return in;
}

}  // namespace echotwin::core
