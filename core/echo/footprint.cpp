#include "core/echo/footprint.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>

namespace echotwin::core {

FootprintTable::FootprintTable(double ka, double floor_db) : beam_(ka, floor_db), b_(incidence_nodes * tilt_nodes) {
  const double deg = std::numbers::pi / 180.0;
  std::vector<double> cos_phi(azimuth_nodes);
  for (int k = 0; k < azimuth_nodes; ++k) cos_phi[k] = std::cos((k + 0.5) * std::numbers::pi / azimuth_nodes);
  for (std::size_t it = 0; it < tilt_nodes; ++it) {
    const double t = static_cast<double>(it) * tilt_step_deg * deg;
    const double ct = std::cos(t), st = std::sin(t);
    for (std::size_t ii = 0; ii < incidence_nodes; ++ii) {
      const double th = static_cast<double>(ii) * incidence_step_deg * deg;
      const double ci = std::cos(th), si = std::sin(th);
      double sum = 0.0;
      for (int k = 0; k < azimuth_nodes; ++k) {
        sum += beam_.two_way_from_cos(ci * ct + si * st * cos_phi[k]);
      }
      b_[it * incidence_nodes + ii] = static_cast<float>(sum / azimuth_nodes);
    }
  }
}

std::shared_ptr<const FootprintTable> FootprintTable::get(double ka, double floor_db) {
  static std::mutex m;
  static std::map<std::pair<double, double>, std::shared_ptr<const FootprintTable>> cache;
  std::lock_guard<std::mutex> lock(m);
  auto& slot = cache[{ka, floor_db}];
  if (!slot) slot = std::make_shared<const FootprintTable>(ka, floor_db);
  return slot;
}

std::vector<float> sigma_on_incidence_grid(double (*sb_db_at_grazing)(const void*, double), const void* ctx) {
  std::vector<float> s(FootprintTable::incidence_nodes);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double incidence = static_cast<double>(i) * FootprintTable::incidence_step_deg;
    const double grazing = std::max(90.0 - incidence, 1e-3);
    s[i] = static_cast<float>(std::pow(10.0, sb_db_at_grazing(ctx, grazing) / 10.0));
  }
  return s;
}

}  // namespace echotwin::core
