#pragma once
// The wind's near-surface bubble band (acoustics.md §1.14) as both bubble stages see it: Sv just
// below the surface growing 40 log10 of the wind over its reference, falling by 1/e per e-folding
// depth. The bubbles stage draws its backscatter; bubble_attenuation the extinction the same
// bubbles cause (docs/model.md "Bubble attenuation").

#include <algorithm>
#include <cmath>

#include "core/echo/stages/ping_job.hpp"

namespace echotwin::core::stages {

struct BubbleBand {
  double surface_sv_db = 0.0;  ///< Sv just below the surface at the scene's wind (dB)
  double e_folding_m = 0.1;    ///< depth over which s_v falls by 1/e (m, >= 0.1)

  /// Sv (dB) at depth z_m below the surface.
  double sv_db(double z_m) const { return surface_sv_db - db_per_neper_intensity * z_m / e_folding_m; }
};

inline BubbleBand bubble_band(const EchoConfig& config) {
  const auto& bc = *config.phenomena.bubbles;
  const double wind = std::max(0.0, config.water.wind_speed_mps);
  return {bc.surface_sv_db + 40.0 * std::log10(std::max(wind, 0.1) / bc.reference_wind_mps), std::max(0.1, bc.e_folding_depth_m)};
}

}  // namespace echotwin::core::stages
