#pragma once
// An S-57 ENC cell, read once through GDAL's S57 driver and held in memory (DESIGN §5.7).
// Depth: the band of the DEPARE/DRGARE areas at the point (minimum DRVAL1 wins), refined inside
// the band from DEPCNT contours and SOUNDG soundings, and never outside it (docs/charts.md §S-57).
// Sediment: SBDARE NATSUR through sediment_for_natsur. OBSTRN, WRECKS, UWTROC: point targets.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/chart/depth_source.hpp"

namespace echotwin::core {

struct S57Options {
  /// With only one bounding contour known, the depth ramps from that contour's value to the band's
  /// middle over this distance (m).
  double contour_ramp_m = 250.0;
  /// A sounding pulls the depth toward its value with weight 1/(d^2 + 1 m^2) against a weight
  /// 1/R^2 for "no correction": at d = R the correction is half the sounding's residual (m).
  double sounding_radius_m = 150.0;
  /// The soundings' correction fades linearly to zero over this distance from the edge of the
  /// depth area (m), so the depth is continuous where two bands meet.
  double edge_fade_m = 30.0;
};

class S57Source final : public DepthSource {
 public:
  /// Opens and reads the cell; throws ChartError naming the path when it is missing, not an S-57
  /// cell, or has no depth areas.
  explicit S57Source(const std::string& path, S57Options options = {});
  ~S57Source() override;
  S57Source(const S57Source&) = delete;
  S57Source& operator=(const S57Source&) = delete;

  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::optional<ChartSample> sample_without_slope(GeoPoint p) const override;
  std::string name() const override;
  std::vector<PointTarget> point_targets() const override;
  /// The catalogue names of the cell's SBDARE NATSUR codes (sediment_for_natsur).
  std::vector<std::string> sediments() const override;

  /// The band of the shallowest depth area touching p, and how many depth areas touch p.
  struct BandHit {
    DepthBand band;
    int area_count = 0;
  };
  std::optional<BandHit> depth_band(GeoPoint p) const;
  /// The first NATSUR code of the SBDARE area at p.
  std::optional<int> natsur(GeoPoint p) const;
  /// The refined depth below chart datum at p (m), inside depth_band(p).
  std::optional<double> depth_m(GeoPoint p) const;
  /// Features read per layer (only the layers this source uses).
  const std::map<std::string, int>& feature_counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echotwin::core
