#include "core/ship/route.hpp"

#include <cmath>
#include <stdexcept>

#include "core/geo/local_frame.hpp"

namespace echotwin::core {

Route::Route(std::vector<GeoPoint> waypoints, bool loop) : loop_(loop) {
  if (waypoints.size() < 2) throw std::invalid_argument("a route needs at least two waypoints");
  if (loop) waypoints.push_back(waypoints.front());
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const auto leg = geodesic_inverse(waypoints[i], waypoints[i + 1]);
    if (leg.distance_m <= 0.0) continue;  // repeated waypoint
    legs_.push_back({waypoints[i], leg.azimuth_deg, leg.distance_m, total_m_});
    total_m_ += leg.distance_m;
  }
  if (legs_.empty()) throw std::invalid_argument("a route needs two distinct waypoints");
}

RoutePose Route::pose_at(double distance_m) const {
  bool finished = false;
  if (loop_) {
    distance_m = std::fmod(distance_m, total_m_);
    if (distance_m < 0) distance_m += total_m_;
  } else if (distance_m >= total_m_) {
    distance_m = total_m_;
    finished = true;
  } else if (distance_m < 0) {
    distance_m = 0;
  }
  std::size_t i = 0;
  while (i + 1 < legs_.size() && distance_m >= legs_[i + 1].start_m) ++i;
  const auto& leg = legs_[i];
  const auto p = geodesic_direct(leg.from, leg.azimuth_deg, distance_m - leg.start_m);
  return {p.point, p.azimuth_deg, finished};
}

}  // namespace echotwin::core
