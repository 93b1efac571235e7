#include "core/chart/synthetic_world.hpp"

#include <algorithm>
#include <cmath>

namespace echotwin::core {

SyntheticWorld::SyntheticWorld(SyntheticWorldParams params)
    : params_(params), frame_(params.origin) {}

double SyntheticWorld::depth_at_local_m(EastNorth en) const {
  const auto& p = params_;
  const double regional = p.slope_mid_depth_m + p.slope_half_range_m * std::tanh(en.east_m / p.slope_scale_m);

  // The channel is dredged: it only ever deepens the natural bed.
  const double off = std::abs(en.east_m - p.channel_centre_east_m);
  double weight = 0.0;
  if (off <= p.channel_half_width_m) {
    weight = 1.0;
  } else if (off < p.channel_half_width_m + p.channel_taper_m) {
    weight = 0.5 * (1.0 + std::cos(std::numbers::pi * (off - p.channel_half_width_m) / p.channel_taper_m));
  }
  double natural = std::max(regional, weight * p.channel_depth_m + (1.0 - weight) * regional);

  // The shoal rises from the local bed to its peak; the Gaussian weight keeps it smooth.
  const double dx = en.east_m - p.shoal_centre.east_m;
  const double dy = en.north_m - p.shoal_centre.north_m;
  const double g = std::exp(-(dx * dx + dy * dy) / (2.0 * p.shoal_sigma_m * p.shoal_sigma_m));
  return natural - g * (natural - p.shoal_peak_depth_m);
}

std::string SyntheticWorld::sediment_at_local(EastNorth en) const {
  const auto& p = params_;
  const double dx = en.east_m - p.shoal_centre.east_m;
  const double dy = en.north_m - p.shoal_centre.north_m;
  if (dx * dx + dy * dy < p.shoal_rock_radius_m * p.shoal_rock_radius_m) return "rock";
  if (std::abs(en.east_m - p.channel_centre_east_m) < p.channel_half_width_m + p.channel_taper_m) return "silt";
  return en.east_m < 0.0 ? "medium-sand" : "clay";
}

std::optional<ChartSample> SyntheticWorld::sample(GeoPoint p) const {
  const EastNorth en = frame_.to_local(p);
  if (std::hypot(en.east_m, en.north_m) > params_.coverage_radius_m) return std::nullopt;

  // Slope from central differences over 1 m: the surface is smooth on that scale.
  constexpr double h = 1.0;
  const double ddx = (depth_at_local_m({en.east_m + h, en.north_m}) - depth_at_local_m({en.east_m - h, en.north_m})) / (2 * h);
  const double ddy = (depth_at_local_m({en.east_m, en.north_m + h}) - depth_at_local_m({en.east_m, en.north_m - h})) / (2 * h);

  ChartSample s;
  s.depth_below_chart_datum_m = depth_at_local_m(en);
  s.slope_deg = rad_to_deg(std::atan(std::hypot(ddx, ddy)));
  s.slope_azimuth_deg = wrap_360_deg(rad_to_deg(std::atan2(ddx, ddy)));
  s.sediment = sediment_at_local(en);
  s.source = name();
  return s;
}

}  // namespace echotwin::core
