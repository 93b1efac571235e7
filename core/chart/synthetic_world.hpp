#pragma once
// The embedded synthetic world: an analytic seabed around a fixed origin, so the daemon and the
// demo need no chart file. Documented, with its landmarks, in docs/scene.md.

#include <optional>
#include <string>

#include "core/chart/depth_source.hpp"
#include "core/geo/local_frame.hpp"

namespace echotwin::core {

/// Parameters of the synthetic world, all in local east/north metres about the origin.
struct SyntheticWorldParams {
  GeoPoint origin{50.10, -10.10};   ///< tangent point of the local frame
  double coverage_radius_m = 20000.0;  ///< beyond this: no data
  // Regional slope: depth = mid + half_range * tanh(east / scale), deepening to the east.
  double slope_mid_depth_m = 30.0;
  double slope_half_range_m = 15.0;
  double slope_scale_m = 1500.0;
  // Shoal: a Gaussian mound rising from the regional slope to peak_depth at its centre.
  EastNorth shoal_centre{800.0, 600.0};
  double shoal_peak_depth_m = 6.0;
  double shoal_sigma_m = 150.0;
  double shoal_rock_radius_m = 300.0;  ///< inside this the bottom is rock
  // Dredged channel running north-south: at least channel_depth inside |east - centre| < half width,
  // tapering (cosine) back to the natural bed over the taper width on each side.
  double channel_centre_east_m = -600.0;
  double channel_half_width_m = 100.0;
  double channel_taper_m = 60.0;
  double channel_depth_m = 28.0;
};

class SyntheticWorld final : public DepthSource {
 public:
  explicit SyntheticWorld(SyntheticWorldParams params = {});

  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::string name() const override { return "builtin"; }

  /// Depth below chart datum (m) at local coordinates; defined everywhere (no coverage check).
  double depth_at_local_m(EastNorth en) const;
  /// Sediment catalogue name at local coordinates.
  std::string sediment_at_local(EastNorth en) const;
  const SyntheticWorldParams& params() const { return params_; }
  const LocalFrame& frame() const { return frame_; }

 private:
  SyntheticWorldParams params_;
  LocalFrame frame_;
};

}  // namespace echotwin::core
