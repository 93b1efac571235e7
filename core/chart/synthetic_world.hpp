#pragma once
// The embedded synthetic world: an analytic seabed around a fixed origin, so the daemon and the
// demo need no chart file. Documented, with its landmarks, in docs/scene.md; the parameters a scene
// can set are in docs/charts.md.

#include <optional>
#include <string>
#include <vector>

#include "core/chart/depth_source.hpp"
#include "core/geo/local_frame.hpp"

namespace echotwin::core {

/// A Gaussian mound rising from the local bed to peak_depth_m at its centre.
struct SyntheticShoal {
  EastNorth centre;
  double peak_depth_m = 6.0;
  double sigma_m = 150.0;
  double rock_radius_m = 0.0;  ///< inside this the bottom is rock (0: the sediment is left alone)
  friend bool operator==(const SyntheticShoal&, const SyntheticShoal&) = default;
};

/// A dredged channel along the segment from -> to: at least depth_m within half_width_m of the
/// centre line, tapering (cosine) back to the natural bed over taper_m on each side.
struct SyntheticChannel {
  EastNorth from;
  EastNorth to;
  double half_width_m = 100.0;
  double taper_m = 60.0;
  double depth_m = 20.0;
  std::string sediment = "silt";  ///< over the dredged width and its tapers
  friend bool operator==(const SyntheticChannel&, const SyntheticChannel&) = default;
};

/// A wreck: a point target whose top is height_m above the bed under it.
struct SyntheticWreck {
  EastNorth position;
  double height_m = 5.0;
  friend bool operator==(const SyntheticWreck&, const SyntheticWreck&) = default;
};

/// A disc of one sediment, laid over everything but rock shoals. Later zones win over earlier ones.
struct SyntheticSedimentZone {
  EastNorth centre;
  double radius_m = 500.0;
  std::string sediment;
  friend bool operator==(const SyntheticSedimentZone&, const SyntheticSedimentZone&) = default;
};

/// Parameters of the synthetic world, all in local east/north metres about the origin.
/// The defaults are the embedded world of docs/scene.md; the vectors are empty by default.
struct SyntheticWorldParams {
  GeoPoint origin{50.10, -10.10};   ///< tangent point of the local frame
  double coverage_radius_m = 20000.0;  ///< beyond this: no data
  // Regional slope: depth = mid + half_range * tanh(u / scale), u the distance along
  // slope_azimuth_deg (the direction in which the bed deepens; 90 = east).
  double slope_mid_depth_m = 30.0;
  double slope_half_range_m = 15.0;
  double slope_scale_m = 1500.0;
  double slope_azimuth_deg = 90.0;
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
  // Regional sediment: west_sediment where the local east < 0, east_sediment elsewhere.
  std::string west_sediment = "medium-sand";
  std::string east_sediment = "clay";
  // Further features a scene can place.
  std::vector<SyntheticShoal> extra_shoals;
  std::vector<SyntheticChannel> extra_channels;
  std::vector<SyntheticWreck> wrecks;
  std::vector<SyntheticSedimentZone> sediment_zones;
  friend bool operator==(const SyntheticWorldParams&, const SyntheticWorldParams&) = default;
};

class SyntheticWorld final : public DepthSource {
 public:
  explicit SyntheticWorld(SyntheticWorldParams params = {});

  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::optional<ChartSample> sample_without_slope(GeoPoint p) const override;
  std::string name() const override { return "builtin"; }
  std::vector<PointTarget> point_targets() const override;
  std::vector<std::string> sediments() const override;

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
