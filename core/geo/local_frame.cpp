#include "core/geo/local_frame.hpp"

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>

namespace echotwin::core {

struct LocalFrame::Impl {
  GeographicLib::LocalCartesian lc;
};

LocalFrame::LocalFrame(GeoPoint origin)
    : origin_(origin),
      impl_(std::make_unique<Impl>(Impl{GeographicLib::LocalCartesian(
          origin.lat_deg, origin.lon_deg, 0.0, GeographicLib::Geocentric::WGS84())})) {}
LocalFrame::~LocalFrame() = default;
LocalFrame::LocalFrame(const LocalFrame& o) : origin_(o.origin_), impl_(std::make_unique<Impl>(*o.impl_)) {}
LocalFrame& LocalFrame::operator=(const LocalFrame& o) {
  if (this != &o) {
    origin_ = o.origin_;
    impl_ = std::make_unique<Impl>(*o.impl_);
  }
  return *this;
}

EastNorth LocalFrame::to_local(GeoPoint p) const {
  double x = 0, y = 0, z = 0;
  impl_->lc.Forward(p.lat_deg, p.lon_deg, 0.0, x, y, z);
  return {x, y};
}

GeoPoint LocalFrame::to_geo(EastNorth en) const {
  // Points on the tangent plane lie slightly above the ellipsoid; the height is discarded.
  double lat = 0, lon = 0, h = 0;
  impl_->lc.Reverse(en.east_m, en.north_m, 0.0, lat, lon, h);
  return {lat, lon};
}

GeodesicLeg geodesic_inverse(GeoPoint a, GeoPoint b) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  double s12 = 0, azi1 = 0, azi2 = 0;
  g.Inverse(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg, s12, azi1, azi2);
  return {s12, wrap_360_deg(azi1)};
}

GeodesicPoint geodesic_direct(GeoPoint a, double azimuth_deg, double distance_m) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  double lat2 = 0, lon2 = 0, azi2 = 0;
  g.Direct(a.lat_deg, a.lon_deg, azimuth_deg, distance_m, lat2, lon2, azi2);
  return {{lat2, lon2}, wrap_360_deg(azi2)};
}

}  // namespace echotwin::core
