#include "core/chart/route_depth_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace echotwin::core {

double sinusoidal_factor(double m, double n) {
  if (!(n > 0.0)) return 1.0;
  return std::sin(std::numbers::pi * std::clamp(m / n, 0.0, 1.0) / 2.0);
}

RouteDepthSource::RouteDepthSource(std::vector<RouteDepthPoint> points, double corridor_half_width_m,
                                   std::string sediment)
    : half_width_m_(corridor_half_width_m), sediment_(std::move(sediment)) {
  if (points.size() < 2) throw std::invalid_argument("route depths need at least two points");
  for (std::size_t i = 1; i < points.size(); ++i) {
    const auto& a = points[i - 1];
    const auto& b = points[i];
    LocalFrame f(a.position);
    const EastNorth end = f.to_local(b.position);
    const auto g = geodesic_inverse(a.position, b.position);
    legs_.push_back({std::move(f), end, std::hypot(end.east_m, end.north_m), g.azimuth_deg,
                     a.depth_below_chart_datum_m, b.depth_below_chart_datum_m});
  }
}

std::optional<ChartSample> RouteDepthSource::sample(GeoPoint p) const {
  // The leg nearest to p (cross-track), and how far along it p is.
  const Leg* best = nullptr;
  double best_cross = std::numeric_limits<double>::infinity();
  double best_t = 0.0;
  for (const auto& leg : legs_) {
    const EastNorth q = leg.frame.to_local(p);
    const double len2 = leg.length_m * leg.length_m;
    const double t = len2 > 0.0 ? std::clamp((q.east_m * leg.end.east_m + q.north_m * leg.end.north_m) / len2, 0.0, 1.0) : 0.0;
    const double cross = std::hypot(q.east_m - t * leg.end.east_m, q.north_m - t * leg.end.north_m);
    if (cross < best_cross) {
      best_cross = cross;
      best = &leg;
      best_t = t;
    }
  }
  if (!best || best_cross > half_width_m_) return std::nullopt;

  ChartSample s;
  const double sigma = sinusoidal_factor(best_t, 1.0);
  s.depth_below_chart_datum_m = best->d1_m + (best->d2_m - best->d1_m) * sigma;
  // Along the leg dD/ds = (D2 - D1) (pi / 2L) cos(pi t / 2); across it the law says nothing: 0.
  const double grad = best->length_m > 0.0
                          ? (best->d2_m - best->d1_m) * std::numbers::pi / (2.0 * best->length_m) *
                                std::cos(std::numbers::pi * best_t / 2.0)
                          : 0.0;
  s.slope_deg = rad_to_deg(std::atan(std::abs(grad)));
  s.slope_azimuth_deg = wrap_360_deg(grad >= 0.0 ? best->azimuth_deg : best->azimuth_deg + 180.0);
  s.sediment = sediment_;
  s.source = name();
  return s;
}

}  // namespace echotwin::core
