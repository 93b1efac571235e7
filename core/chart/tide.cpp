#include "core/chart/tide.hpp"

#include <algorithm>

namespace echotwin::core {

double TideModel::height_above_chart_datum_m(double t_s) const {
  if (points.empty()) return 0.0;
  if (t_s <= points.front().t_s) return points.front().height_above_chart_datum_m;
  if (t_s >= points.back().t_s) return points.back().height_above_chart_datum_m;
  const auto hi = std::upper_bound(points.begin(), points.end(), t_s,
                                   [](double t, const TidePoint& p) { return t < p.t_s; });
  const auto lo = hi - 1;
  const double f = (t_s - lo->t_s) / (hi->t_s - lo->t_s);
  return lo->height_above_chart_datum_m + f * (hi->height_above_chart_datum_m - lo->height_above_chart_datum_m);
}

}  // namespace echotwin::core
