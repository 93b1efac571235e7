#pragma once
// The water level above chart datum: the offset between the charted depth and the surface
// (depth below surface = depth below chart datum + water level). Constant, or a table over time.

#include <vector>

namespace echotwin::core {

struct TidePoint {
  double t_s = 0.0;                             ///< time (s, UTC epoch)
  double height_above_chart_datum_m = 0.0;      ///< water level above chart datum (m)
  friend bool operator==(const TidePoint&, const TidePoint&) = default;
};

/// No points: 0 m. One point: that constant. Several (sorted by time): linear between them and
/// held at the first and last values outside the table.
struct TideModel {
  std::vector<TidePoint> points;
  double height_above_chart_datum_m(double t_s) const;
  friend bool operator==(const TideModel&, const TideModel&) = default;
};

}  // namespace echotwin::core
