#pragma once
// S_b against grazing angle tabulated once per (sediment, frequency, sound speed), for the echo engine,
// which asks for many incidence angles per ping. Linear interpolation in dB on a two-part grid:
//  - below 8 deg, 32 nodes per octave of theta (relative spacing <= 1/32), from 2^-10 deg ~ 0.001 deg:
//    at low angles S_b follows power laws of theta (shadowing ~ theta, perturbation ~ theta^4), which
//    a geometric grid follows with a constant relative error; the index comes from the exponent bits;
//  - from 8 to 90 deg, a uniform 0.02 deg step: the Kirchhoff lobe near 90 deg and the blends are
//    smooth on that scale for every catalogue sediment at 10-400 kHz.
// Its error against JacksonModel is measured in tests/unit/core_seabed_table_test.cpp (docs/model.md).

#include <vector>

#include "core/seabed/jackson.hpp"

namespace echotwin::core {

class BackscatterTable {
 public:
  /// Tabulates the model at every grid node (a few thousand exact evaluations).
  explicit BackscatterTable(const JacksonModel& model);

  /// S_b (dB) at a grazing angle (degrees), same conventions as JacksonModel::sb_db: no_return_sb_db
  /// for theta <= 0 or NaN, mirrored for 90 < theta < 180. Below the grid (< ~0.001 deg) it falls back to
  /// the exact model.
  double sb_db(double grazing_deg) const {
    if (grazing_deg >= split_deg) {
      if (grazing_deg > 90.0) {
        if (!(grazing_deg < 180.0)) return no_return_sb_db;
        grazing_deg = 180.0 - grazing_deg;
        if (grazing_deg < split_deg) return low_sb_db(grazing_deg);
      }
      const double x = (grazing_deg - split_deg) * inv_step_;
      std::size_t i = static_cast<std::size_t>(x);
      if (i > uniform_.size() - 2) i = uniform_.size() - 2;
      const double f = x - static_cast<double>(i);
      return uniform_[i] + f * (uniform_[i + 1] - uniform_[i]);
    }
    return low_sb_db(grazing_deg);
  }

  const JacksonModel& model() const { return model_; }
  /// Number of tabulated nodes.
  std::size_t size() const { return octave_.size() + uniform_.size() - 1; }  // split node shared
  /// Node angles in ascending order (degrees), for error scans.
  std::vector<double> node_angles_deg() const;

  static constexpr int octaves = 13;          ///< 2^-10 ... 2^3 deg
  static constexpr int nodes_per_octave_log2 = 5;  ///< 32 nodes per octave
  static constexpr double lowest_deg = 1.0 / 1024.0;
  static constexpr double split_deg = 8.0;
  static constexpr double uniform_step_deg = 0.02;

 private:
  double low_sb_db(double grazing_deg) const;
  static double octave_node_deg(std::size_t idx);

  JacksonModel model_;
  double inv_step_;
  std::vector<float> octave_;   ///< octaves * 32 + 1 nodes; the last is split_deg
  std::vector<float> uniform_;  ///< split_deg ... 90 deg
};

}  // namespace echotwin::core
