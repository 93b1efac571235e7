#include "core/chart/synthetic_world.hpp"

#include <algorithm>
#include <cmath>

namespace echotwin::core {

namespace {

// Weight of a dredged cross-section at distance off_m from its centre line: 1 inside the half
// width, a raised-cosine taper to 0 over taper_m, so the bed stays continuous and smooth.
double channel_weight(double off_m, double half_width_m, double taper_m) {
  if (off_m <= half_width_m) return 1.0;
  if (taper_m > 0.0 && off_m < half_width_m + taper_m)
    return 0.5 * (1.0 + std::cos(std::numbers::pi * (off_m - half_width_m) / taper_m));
  return 0.0;
}

double distance_to_segment_m(EastNorth p, EastNorth a, EastNorth b) {
  const double vx = b.east_m - a.east_m, vy = b.north_m - a.north_m;
  const double wx = p.east_m - a.east_m, wy = p.north_m - a.north_m;
  const double len2 = vx * vx + vy * vy;
  const double t = len2 > 0.0 ? std::clamp((wx * vx + wy * vy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(wx - t * vx, wy - t * vy);
}

double mound(double bed_m, EastNorth en, EastNorth centre, double peak_m, double sigma_m) {
  const double dx = en.east_m - centre.east_m;
  const double dy = en.north_m - centre.north_m;
  const double g = std::exp(-(dx * dx + dy * dy) / (2.0 * sigma_m * sigma_m));
  return bed_m - g * (bed_m - peak_m);
}

bool within(EastNorth en, EastNorth c, double r_m) {
  const double dx = en.east_m - c.east_m, dy = en.north_m - c.north_m;
  return dx * dx + dy * dy < r_m * r_m;
}

}  // namespace

SyntheticWorld::SyntheticWorld(SyntheticWorldParams params)
    : params_(std::move(params)), frame_(params_.origin) {}

double SyntheticWorld::depth_at_local_m(EastNorth en) const {
  const auto& p = params_;
  // The default azimuth (090) is kept exact: u is then the east coordinate itself.
  const double u = p.slope_azimuth_deg == 90.0
                       ? en.east_m
                       : en.east_m * std::sin(deg_to_rad(p.slope_azimuth_deg)) +
                             en.north_m * std::cos(deg_to_rad(p.slope_azimuth_deg));
  const double regional = p.slope_mid_depth_m + p.slope_half_range_m * std::tanh(u / p.slope_scale_m);

  // Channels are dredged: they only ever deepen the natural bed.
  const double w = channel_weight(std::abs(en.east_m - p.channel_centre_east_m), p.channel_half_width_m, p.channel_taper_m);
  double natural = std::max(regional, w * p.channel_depth_m + (1.0 - w) * regional);
  for (const auto& c : p.extra_channels) {
    const double wc = channel_weight(distance_to_segment_m(en, c.from, c.to), c.half_width_m, c.taper_m);
    natural = std::max(natural, wc * c.depth_m + (1.0 - wc) * natural);
  }

  // Shoals rise from the local bed to their peaks; the Gaussian weight keeps them smooth.
  double d = mound(natural, en, p.shoal_centre, p.shoal_peak_depth_m, p.shoal_sigma_m);
  for (const auto& s : p.extra_shoals) d = mound(d, en, s.centre, s.peak_depth_m, s.sigma_m);
  return d;
}

std::string SyntheticWorld::sediment_at_local(EastNorth en) const {
  const auto& p = params_;
  if (within(en, p.shoal_centre, p.shoal_rock_radius_m)) return "rock";
  for (const auto& s : p.extra_shoals)
    if (s.rock_radius_m > 0.0 && within(en, s.centre, s.rock_radius_m)) return "rock";
  for (auto z = p.sediment_zones.rbegin(); z != p.sediment_zones.rend(); ++z)
    if (within(en, z->centre, z->radius_m)) return z->sediment;
  for (const auto& c : p.extra_channels)
    if (distance_to_segment_m(en, c.from, c.to) < c.half_width_m + c.taper_m) return c.sediment;
  if (std::abs(en.east_m - p.channel_centre_east_m) < p.channel_half_width_m + p.channel_taper_m) return "silt";
  return en.east_m < 0.0 ? p.west_sediment : p.east_sediment;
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

std::optional<ChartSample> SyntheticWorld::sample_without_slope(GeoPoint p) const {
  const EastNorth en = frame_.to_local(p);
  if (std::hypot(en.east_m, en.north_m) > params_.coverage_radius_m) return std::nullopt;
  ChartSample s;
  s.depth_below_chart_datum_m = depth_at_local_m(en);
  s.sediment = sediment_at_local(en);
  s.source = name();
  return s;
}

std::vector<std::string> SyntheticWorld::sediments() const {
  // Every branch of sediment_at_local.
  const auto& p = params_;
  std::vector<std::string> out;
  auto add = [&](const std::string& s) {
    if (!s.empty() && std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  };
  if (p.shoal_rock_radius_m > 0.0) add("rock");
  for (const auto& s : p.extra_shoals)
    if (s.rock_radius_m > 0.0) add("rock");
  for (const auto& z : p.sediment_zones) add(z.sediment);
  for (const auto& c : p.extra_channels) add(c.sediment);
  add("silt");  // the main channel and its tapers
  add(p.west_sediment);
  add(p.east_sediment);
  return out;
}

std::vector<PointTarget> SyntheticWorld::point_targets() const {
  std::vector<PointTarget> out;
  for (const auto& w : params_.wrecks)
    out.push_back({frame_.to_geo(w.position), depth_at_local_m(w.position) - w.height_m, "wreck"});
  return out;
}

}  // namespace echotwin::core
