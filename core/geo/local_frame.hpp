#pragma once
// Local east-north-up tangent plane about an origin, on the WGS 84 ellipsoid (GeographicLib).

#include <memory>

#include "core/units.hpp"

namespace echotwin::core {

class LocalFrame {
 public:
  /// @param[in] origin the tangent point (degrees); heights are taken as 0 m.
  explicit LocalFrame(GeoPoint origin);
  ~LocalFrame();
  LocalFrame(const LocalFrame&);
  LocalFrame& operator=(const LocalFrame&);

  GeoPoint origin() const { return origin_; }
  /// Position to east/north metres on the tangent plane.
  EastNorth to_local(GeoPoint p) const;
  /// East/north metres on the tangent plane back to a position.
  GeoPoint to_geo(EastNorth en) const;

 private:
  struct Impl;
  GeoPoint origin_;
  std::unique_ptr<Impl> impl_;
};

/// Geodesic distance (m) and initial azimuth (degrees from true north) from a to b on WGS 84.
struct GeodesicLeg {
  double distance_m = 0.0;
  double azimuth_deg = 0.0;
};
GeodesicLeg geodesic_inverse(GeoPoint a, GeoPoint b);

/// The point distance_m along the geodesic from a with initial azimuth azimuth_deg, and the
/// azimuth (degrees) of the geodesic there.
struct GeodesicPoint {
  GeoPoint point;
  double azimuth_deg = 0.0;
};
GeodesicPoint geodesic_direct(GeoPoint a, double azimuth_deg, double distance_m);

}  // namespace echotwin::core
