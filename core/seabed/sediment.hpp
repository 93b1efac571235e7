#pragma once
// The seven Jackson / APL-UW sediment inputs, their allowed ranges, and the sediment catalogues:
//  - "seed": the seed paper's eight classes (Li et al. 2024, Table 3 names) with the APL-UW grain-size
//    regressions (APL-UW TR 9407 §IV, via the CASS `gsiz2des` port) where a grain size is given;
//  - "apl":  the APL-UW classes from mean grain size M_z = -1 ... 9 phi in 0.5 steps plus rock,
//    cobble and rough rock;
//  - "seed-table3": the seed's Table 3 exactly as printed (including its nu typo for the three
//    coarsest sands), kept apart so the seed's figures can be reproduced.
// See docs/model.md and ../shared/reference/jackson-model.md §2, §4, §5.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.hpp"

namespace echotwin::core {

/// Jackson model inputs (seed Table 1). All dimensionless except the spectral strength.
struct SedimentParams {
  double density_ratio = 0.0;            ///< rho: sediment / water density
  double sound_speed_ratio = 0.0;        ///< nu: sediment / water sound speed
  double loss_parameter = 0.0;           ///< delta: Im/Re of the sediment wavenumber
  double volume_parameter = 0.0;         ///< sigma2: volume scattering / attenuation (attenuation in dB/m)
  double spectral_exponent = 0.0;        ///< gamma: roughness spectrum exponent, 2 < gamma < 4
  double spectral_strength_cm4 = 0.0;    ///< w2: roughness spectrum strength (cm^4, at h0 = 1 cm)
  friend bool operator==(const SedimentParams&, const SedimentParams&) = default;
};

/// A parameter outside its allowed range: names the parameter, its allowed range and the value.
struct ParamRangeError {
  std::string parameter;  ///< e.g. "gamma"
  std::string allowed;    ///< e.g. "2 < gamma < 4"
  double value = 0.0;
  std::string message() const;
};

/// Allowed ranges, chosen so that every value inside gives a finite, bounded result (tested by the
/// stability sweeps in tests/unit/core_seabed_stability_test.cpp):
///   0.01 <= rho <= 10, 0.5 <= nu <= 5, 0 <= delta <= 1, 0 <= sigma2 <= 0.1, 2 < gamma < 4,
///   0 < w2 <= 10 cm^4.
/// NaN is rejected everywhere.
std::optional<ParamRangeError> check_params(const SedimentParams& p);

/// 100 Hz <= f <= 10 MHz. The APL-UW handbook covers 10-100 kHz; outside that is extrapolation.
std::optional<ParamRangeError> check_frequency_hz(double frequency_hz);
/// 1000 <= c <= 2000 m/s.
std::optional<ParamRangeError> check_sound_speed_mps(double sound_speed_mps);

/// APL-UW grain-size regressions (TR 9407 §IV.A.4; CASS gsiz2des): the six non-rock inputs from
/// the mean grain size M_z (phi units, M_z = -log2(d_mm)); valid for -1 <= M_z <= 9.
SedimentParams params_from_grain_size_phi(double mz_phi);

/// Mean grain size in phi from a diameter in mm.
double grain_size_phi_from_mm(double diameter_mm);

struct Sediment {
  std::string name;                    ///< canonical catalogue name, lower-case, hyphenated
  std::string catalogue;               ///< "seed", "apl" or "seed-table3"
  std::optional<double> mean_grain_size_phi;  ///< M_z when the parameters come from the regressions
  SedimentParams params;
  std::string source;                  ///< where the numbers come from
};

/// Every catalogue, in display order: seed (rock ... clay), apl, seed-table3.
std::span<const Sediment> sediment_catalogue();
/// The eight seed classes, in the seed's Fig. 8 order (rock first, clay last).
std::span<const Sediment> seed_sediments();

/// Name normalisation used by find_sediment: lower case, spaces, underscores and en dashes become
/// hyphens ("Open Sand" -> "open-sand", "sand–gravel" -> "sand-gravel").
std::string normalise_sediment_name(std::string_view name);

/// Looks a sediment up by canonical name or alias: "open-sand" = coarse-sand, "mucky" = silt,
/// "gravel" = sand-gravel (seed names), and names of the other catalogues as listed.
const Sediment* find_sediment(std::string_view name);

/// Alias -> canonical name pairs, for listings.
std::span<const std::pair<std::string_view, std::string_view>> sediment_aliases();

}  // namespace echotwin::core
