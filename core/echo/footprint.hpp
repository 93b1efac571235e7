#pragma once
// The tables behind the L1 bottom echo (acoustics.md §1.6, §3.2).
//
// For a planar seabed at perpendicular distance P from the transducer, every point at slant range
// r sees the same incidence angle, cos(theta_i) = P / r, and the points at that range form a circle
// of area dA = 2 pi r dr around the foot of the perpendicular. If the beam axis is tilted by t from
// that perpendicular (roll, pitch and seabed slope together), a point at azimuth phi on the circle
// is off the axis by theta with cos(theta) = cos(theta_i) cos(t) + sin(theta_i) sin(t) cos(phi).
// So the mean-intensity range kernel is exactly
//   K(r) = SL sigma_b(theta_i) 10^(-2 alpha r / 10) r^-3 * 2 pi * B(theta_i, t),
//   B(theta_i, t) = (1 / 2 pi) integral over phi of b^4(theta)
// for any tilt of an axisymmetric beam over a plane. B depends only on the beam (ka, side-lobe
// floor); it is tabulated once per beam and shared by every engine in the process.

#include <memory>
#include <vector>

#include "core/acoustics/acoustics.hpp"

namespace echotwin::core {

class FootprintTable {
 public:
  static constexpr double incidence_step_deg = 0.05;
  static constexpr double tilt_step_deg = 0.5;
  static constexpr std::size_t incidence_nodes = 1801;  ///< 0 ... 90 deg
  static constexpr std::size_t tilt_nodes = 181;        ///< 0 ... 90 deg
  static constexpr int azimuth_nodes = 128;             ///< midpoint rule over [0, pi] (symmetric)

  FootprintTable(double ka, double floor_db);

  /// The shared table for a beam (built on first use, then cached for the process).
  static std::shared_ptr<const FootprintTable> get(double ka, double floor_db);

  const BeamPattern& beam() const { return beam_; }
  /// B at an incidence angle (index units: incidence_deg / incidence_step_deg) for a tilt row
  /// pair (lo row, weight of the next row).
  const float* row(std::size_t tilt_index) const { return &b_[tilt_index * incidence_nodes]; }

 private:
  BeamPattern beam_;
  std::vector<float> b_;
};

/// sigma_b (linear, per unit area per sr) on the FootprintTable incidence grid, for one sediment at
/// one frequency: from the Jackson table (core/seabed) or from an analytic law.
std::vector<float> sigma_on_incidence_grid(double (*sb_db_at_grazing)(const void*, double), const void* ctx);

}  // namespace echotwin::core
