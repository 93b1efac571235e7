#pragma once
// The seed's display alpha (Li et al. 2024 §3.2, Table 4, Fig. 8): the L0 image shades each sediment by
// an alpha (transparency, %) derived from S_b at the beam's 60 deg grazing angle; a stronger echo is
// less transparent. The seed does not publish its mapping or its frequency. Ours is the log-linear law
//   alpha_percent = exp(c0 + c1 S_b),  c1 < 0  (alpha halves for every 6.9 dB more backscatter),
// least-squares fitted (in ln alpha) to Table 4 with S_b(60 deg) of the seed's Table 3 sediments as
// printed, computed by this model at 50 kHz (the FE-800 class's low channel). It reproduces Table 4's
// ordering exactly and its values within 1.1 percentage points (docs/model.md lists the residuals).

namespace echotwin::core {

inline constexpr double display_alpha_c0 = 0.0779;
inline constexpr double display_alpha_c1_per_db = -0.10046;
/// The frequency the mapping was fitted at (Hz).
inline constexpr double display_alpha_frequency_hz = 50000.0;
/// The seed's beam pitch angle for Table 4 (degrees).
inline constexpr double display_alpha_grazing_deg = 60.0;
/// Worst |fit - Table 4| over the eight sediments (percentage points), asserted in the unit test.
inline constexpr double display_alpha_max_table4_error_percent = 1.1;

/// Transparency (%) in [0, 100] for a backscattering strength (dB); 100 (invisible) for no return or NaN.
double display_alpha_percent(double sb_db);

}  // namespace echotwin::core
