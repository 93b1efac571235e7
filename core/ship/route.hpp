#pragma once
// Sailing a route: legs are geodesics between waypoints on WGS 84.

#include <vector>

#include "core/scene/scene.hpp"
#include "core/units.hpp"

namespace echotwin::core {

struct RoutePose {
  GeoPoint position;
  double heading_deg = 0.0;  ///< along the geodesic, degrees true
  bool finished = false;     ///< past the end of a route that does not loop
  friend bool operator==(const RoutePose&, const RoutePose&) = default;
};

class Route {
 public:
  /// @param[in] waypoints at least two points; with loop, a closing leg back to the first is added.
  Route(std::vector<GeoPoint> waypoints, bool loop);
  explicit Route(const RouteConfig& rc) : Route(rc.waypoints, rc.loop) {}

  /// Total length (m), including the closing leg when looping.
  double length_m() const { return total_m_; }
  /// The pose after sailing distance_m from the first waypoint (wraps when looping).
  RoutePose pose_at(double distance_m) const;

 private:
  struct Leg {
    GeoPoint from;
    double azimuth_deg;
    double length_m;
    double start_m;
  };
  std::vector<Leg> legs_;
  double total_m_ = 0.0;
  bool loop_ = false;
};

}  // namespace echotwin::core
