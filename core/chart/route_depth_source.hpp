#pragma once
// Sparse depths along a planned route, as an electronic chart hands them to the sounder in the
// seed paper (Li et al. 2024, "Interpolation" before eq. 30): between two adjacent depth points
// the depth follows sigma = sin(pi m / 2n), D = D1 + (D2 - D1) sigma, where m/n is the fraction
// of the leg sailed. (The paper prints D1 + (D1 - D2) sigma, which would move away from D2 and
// not reach it at m = n; we take the form that joins the two points.)

#include <optional>
#include <string>
#include <vector>

#include "core/chart/depth_source.hpp"
#include "core/geo/local_frame.hpp"

namespace echotwin::core {

struct RouteDepthPoint {
  GeoPoint position;
  double depth_below_chart_datum_m = 0.0;
  friend bool operator==(const RouteDepthPoint&, const RouteDepthPoint&) = default;
};

/// The seed's interpolation factor for the m-th of n steps: sin(pi m / (2 n)), in [0, 1].
double sinusoidal_factor(double m, double n);

class RouteDepthSource final : public DepthSource {
 public:
  /// @param[in] points at least two, in sailing order
  /// @param[in] corridor_half_width_m beyond this cross-track distance from the route: no data
  /// @param[in] sediment reported for every covered point; empty = unknown
  RouteDepthSource(std::vector<RouteDepthPoint> points, double corridor_half_width_m, std::string sediment = "");

  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::string name() const override { return "route_depths"; }
  std::vector<std::string> sediments() const override {
    return sediment_.empty() ? std::vector<std::string>{} : std::vector<std::string>{sediment_};
  }

 private:
  struct Leg {
    LocalFrame frame;  ///< tangent plane at the leg's first point
    EastNorth end;     ///< the leg's second point in that frame
    double length_m;
    double azimuth_deg;
    double d1_m, d2_m;
  };
  std::vector<Leg> legs_;
  double half_width_m_;
  std::string sediment_;
};

}  // namespace echotwin::core
