#pragma once
// Small planar geometry on lon/lat (x = lon, y = lat) for chart areas held in memory, so queries
// never go back to OGR (which has no spatial index for S-57 layers and is slow per call).

#include <algorithm>
#include <cmath>
#include <vector>

namespace echotwin::core::planar {

struct Xy {
  double x = 0.0;  ///< longitude (degrees) or east (m)
  double y = 0.0;  ///< latitude (degrees) or north (m)
};

struct Box {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  void add(Xy p) { x0 = std::min(x0, p.x); y0 = std::min(y0, p.y); x1 = std::max(x1, p.x); y1 = std::max(y1, p.y); }
  bool contains(Xy p, double tol) const { return p.x >= x0 - tol && p.x <= x1 + tol && p.y >= y0 - tol && p.y <= y1 + tol; }
};

using Ring = std::vector<Xy>;  ///< closed: the last point repeats the first

/// Polygons with holes; several outer rings for a multipolygon. Even-odd rule over all rings.
struct Area {
  std::vector<Ring> rings;
  Box box;
};

inline double distance_to_segment(Xy p, Xy a, Xy b) {
  const double vx = b.x - a.x, vy = b.y - a.y;
  const double wx = p.x - a.x, wy = p.y - a.y;
  const double len2 = vx * vx + vy * vy;
  const double t = len2 > 0.0 ? std::clamp((wx * vx + wy * vy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(wx - t * vx, wy - t * vy);
}

/// Inside or on the boundary (within tol, in the area's units). On the boundary counts, as OGR's
/// Intersects does: a point on an edge two depth areas share belongs to both.
inline bool covers(const Area& a, Xy p, double tol) {
  if (!a.box.contains(p, tol)) return false;
  bool inside = false;
  for (const auto& r : a.rings) {
    for (std::size_t i = 1; i < r.size(); ++i) {
      const Xy& u = r[i - 1];
      const Xy& v = r[i];
      if (distance_to_segment(p, u, v) <= tol) return true;
      if ((u.y > p.y) != (v.y > p.y)) {
        const double x_cross = u.x + (p.y - u.y) * (v.x - u.x) / (v.y - u.y);
        if (p.x < x_cross) inside = !inside;
      }
    }
  }
  return inside;
}

}  // namespace echotwin::core::planar
