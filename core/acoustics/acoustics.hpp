#pragma once
// Water-column acoustics for the echo engine (../shared/reference/acoustics.md §1.1-1.5, §1.10):
// sound speed (Mackenzie 1981), seawater absorption (Francois & Garrison 1982), the baffled
// circular piston's beam pattern, source level, spreading, ambient noise and the pulse.
// Pure functions of their arguments; every one returns a finite number for finite input.

#include <cmath>
#include <vector>

namespace echotwin::core {

/// Mackenzie (1981, JASA 70(3) 807-812) nine-term sound speed (m/s).
/// @param[in] temperature_c (deg C; valid 2-30)  @param[in] salinity_psu (ppt; valid 25-40)
/// @param[in] depth_m (m; valid 0-8000). Standard error 0.070 m/s inside the validity range.
double mackenzie_sound_speed_mps(double temperature_c, double salinity_psu, double depth_m);

/// Francois & Garrison (1982, JASA 72(3) 896-907 and 72(6) 1879-1890) absorption (dB/km).
/// @param[in] frequency_hz (Hz; valid 200 Hz-1 MHz) @param[in] temperature_c (deg C)
/// @param[in] salinity_psu (ppt) @param[in] depth_m (m) @param[in] ph
double francois_garrison_db_per_km(double frequency_hz, double temperature_c, double salinity_psu, double depth_m,
                                   double ph = 8.0);

/// One-way pressure directivity of a baffled circular piston, b = 2 J1(x)/x with x = ka sin(theta).
/// @param[in] ka wavenumber times piston radius  @param[in] off_axis_rad angle from the axis (rad)
double piston_directivity(double ka, double off_axis_rad);

/// ka of a piston with a given full one-way -3 dB beam width (deg): ka sin(w/2) = x_3dB, where
/// 2 J1(x)/x = 10^(-3/20) (x_3dB ~ 1.616; acoustics.md §1.4 quotes 1.6137).
double piston_ka_from_beam_width(double beam_width_deg);
/// ka of a piston of a given diameter (m) at a frequency (Hz) and sound speed (m/s): pi D / lambda.
double piston_ka_from_diameter(double diameter_m, double frequency_hz, double sound_speed_mps);
/// Full one-way -3 dB beam width (deg) of a piston with this ka.
double piston_beam_width_deg(double ka);
/// Directivity index 20 log10(ka) (dB), valid for ka >~ 3.
double piston_directivity_index_db(double ka);
/// Equivalent two-way beam angle psi = integral of b^4 over the sphere (sr), numerically (the
/// closed form 5.78/(ka)^2 holds to < 1 % for ka >= 4).
double piston_equivalent_beam_angle_sr(double ka);

/// Source level from electrical power (W), efficiency and directivity index (dB):
/// SL = 170.8 + 10 log P + 10 log eta + DI (dB re 1 uPa at 1 m; textbook relation, Urick).
double source_level_db(double power_w, double efficiency, double directivity_index_db);

/// One-way transmission loss (dB): spherical spreading plus absorption, 20 log R + alpha R.
double transmission_loss_db(double range_m, double alpha_db_per_m);

/// Ambient-noise spectrum level (dB re 1 uPa^2/Hz): wind (50 + 7.5 sqrt(w) + 20 log f
/// - 40 log(f + 0.4)) power-summed with thermal (-15 + 20 log f), f in kHz (Stojanovic 2006, as in
/// acoustics.md §1.1).
double ambient_noise_spectrum_db(double frequency_hz, double wind_speed_mps);

/// Tabulated two-way intensity pattern b^4(theta) of a piston, floored at floor_db (real
/// transducers' side lobes and back radiation); theta in [0, pi].
class BeamPattern {
 public:
  BeamPattern(double ka, double floor_db);
  double ka() const { return ka_; }
  /// b^4 from the cosine of the off-axis angle (no trigonometry: the table is indexed by
  /// sin(theta/2) = sqrt((1 - cos theta) / 2), fine near the axis).
  double two_way_from_cos(double cos_theta) const {
    double u = 0.5 * (1.0 - cos_theta);
    u = u > 0.0 ? std::sqrt(u) : 0.0;
    double x = u * inv_step_u_;
    if (x >= static_cast<double>(by_u_.size() - 1)) return by_u_.back();
    const std::size_t i = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(i);
    return by_u_[i] + f * (by_u_[i + 1] - by_u_[i]);
  }
  /// b^4 at an off-axis angle (rad), linear interpolation in the table.
  double two_way(double off_axis_rad) const {
    double x = off_axis_rad * inv_step_;
    if (!(x >= 0.0)) x = 0.0;
    if (x >= static_cast<double>(table_.size() - 1)) return table_.back();
    const std::size_t i = static_cast<std::size_t>(x);
    const double f = x - static_cast<double>(i);
    return table_[i] + f * (table_[i + 1] - table_[i]);
  }

 private:
  double ka_;
  double inv_step_;
  std::vector<float> table_;
  double inv_step_u_;
  std::vector<float> by_u_;
};

}  // namespace echotwin::core
