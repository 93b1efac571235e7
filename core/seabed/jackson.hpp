#pragma once
// The Jackson / APL-UW (TR 9407, 1994) seabed backscattering model as the seed paper uses it
// (Li et al. 2024 §2.1, eqs. 1-33), restated in ../shared/reference/jackson-model.md §3:
//   S_b = 10 log10(sigma_interface + sigma_volume)
//   sigma_interface = f(y) [f(x) sigma_kr + (1 - f(x)) sigma_cr] + (1 - f(y)) sigma_lr
// with the Kirchhoff term sigma_kr (Mourad & Jackson a, b closed form), the composite-roughness term
// sigma_cr (first-order perturbation x Wagner shadowing x 3-point Gauss-Hermite slope average), the
// empirical large-roughness term sigma_lr (reading "R1", unverified) and the sediment volume term.
//
// Units inside: the water wavenumber k in cm^-1 and w2 in cm^4 (h0 = 1 cm), whatever the caller
// uses outside. Angles: grazing angle from the horizontal, in degrees at the interface.
//
// Every result is finite: "no return" is explicit (has_return = false, sb_db = no_return_sb_db)
// and the cross section is capped at max_sigma (docs/model.md explains both bounds).

#include <complex>

#include "core/result.hpp"
#include "core/seabed/sediment.hpp"

namespace echotwin::core {

/// S_b reported when there is no return (grazing angle <= 0, or sigma below min_sigma).
inline constexpr double no_return_sb_db = -300.0;
/// Cross sections below this (-300 dB) count as no return.
inline constexpr double min_sigma = 1e-30;
/// Cross sections are capped here (+20 dB): only near-mirror beds at normal incidence or far
/// outside the handbook's frequencies reach it, where the incoherent model no longer applies.
inline constexpr double max_sigma = 100.0;
inline constexpr double max_sb_db = 20.0;
/// The water sound speed the seed and the golden values use (m/s).
inline constexpr double default_sound_speed_mps = 1500.0;

/// Per (sediment, frequency, sound speed) constants, jackson-model.md §3.2-3.7.
struct JacksonConstants {
  double k_per_cm = 0.0;          ///< water wavenumber (cm^-1)
  double alpha = 0.0;             ///< gamma/2 - 1
  double a = 0.0;                 ///< Kirchhoff closed-form constant a (may be 0 or inf at gamma extremes; ln_a is exact)
  double b = 0.0;                 ///< Kirchhoff closed-form constant b
  double ln_a = 0.0;
  double ln_b = 0.0;
  double ch2 = 0.0;               ///< structure-function constant C_h^2 (cm^(2-2 alpha))
  double qc = 0.0;                ///< Kirchhoff roughness parameter q_c (dimensionless)
  double ln_qc = 0.0;
  double s2 = 0.0;                ///< large-scale mean-square slope s^2, unclamped (may overflow to inf)
  double s = 0.0;                 ///< rms slope used, clamped to [min_slope, max_slope]
  double theta_s_deg = 0.0;       ///< atan(s) (degrees)
  double c4 = 0.0;                ///< C4 of the Kirchhoff hand-over
  double cos_theta_kdb = 0.0;     ///< cos of the Kirchhoff hand-over angle
  double theta_kdb_deg = 0.0;
  std::complex<double> r90;       ///< flat-interface reflection coefficient at normal incidence
  double theta_c_deg = 0.0;       ///< critical angle used by the large-roughness "fact" (degrees)
  double f_y = 0.0;               ///< weight of the composite model against the large-roughness term
  double sigma1 = 0.0;            ///< large-roughness amplitude sigma_1 (reading R1)
};

/// Slope clamp: s below 1e-12 would divide by zero in the shadowing argument; above 100 (89.4 deg)
/// a "slope" no longer describes a seabed (reached only for gamma -> 2+ or 4-).
inline constexpr double min_slope = 1e-12;
inline constexpr double max_slope = 100.0;

/// Every term at one grazing angle (cross sections dimensionless, per unit area per steradian).
struct BackscatterTerms {
  double grazing_deg = 0.0;
  bool has_return = false;
  std::complex<double> p;     ///< sqrt(kappa^2 - cos^2 theta), Im >= 0
  std::complex<double> r;     ///< reflection coefficient at theta
  double sigma_kr = 0.0;      ///< Kirchhoff
  double sigma_pr = 0.0;      ///< perturbation at theta itself (not slope-averaged)
  double shadow = 0.0;        ///< S(theta, s)
  double sigma_cr = 0.0;      ///< composite roughness = S F(sigma_pr)
  double sigma_v = 0.0;       ///< volume = S F(sigma_v0)
  double sigma_lr = 0.0;      ///< large-roughness empirical term (reading R1)
  double f_x = 0.0;           ///< Kirchhoff weight
  double f_y = 0.0;           ///< composite-vs-large-roughness weight
  double sigma_mr = 0.0;      ///< f_x sigma_kr + (1 - f_x) sigma_cr
  double sigma_interface = 0.0;  ///< f_y sigma_mr + (1 - f_y) sigma_lr (capped)
  double sigma_volume = 0.0;     ///< = sigma_v (capped)
  double sb_db = no_return_sb_db;         ///< 10 log10(sigma_interface + sigma_volume), bounded
  double interface_db = no_return_sb_db;  ///< 10 log10(sigma_interface), bounded
  double volume_db = no_return_sb_db;     ///< 10 log10(sigma_volume), bounded
  /// 10 log10(sigma_mr + sigma_v): the high-confidence "core" without the large-roughness branch.
  double core_sb_db = no_return_sb_db;
};

/// One sediment at one frequency and sound speed; evaluates the closed forms exactly per call.
class JacksonModel {
 public:
  /// Checks every input (sediment params, frequency, sound speed) against its allowed range.
  static Result<JacksonModel, ParamRangeError> create(const SedimentParams& params, double frequency_hz,
                                                      double sound_speed_mps = default_sound_speed_mps);

  const SedimentParams& params() const { return params_; }
  double frequency_hz() const { return frequency_hz_; }
  double sound_speed_mps() const { return sound_speed_mps_; }
  const JacksonConstants& constants() const { return c_; }

  /// All terms at a grazing angle (degrees). theta <= 0, NaN or >= 180 gives no return; angles in
  /// (90, 180) are mirrored to 180 - theta (every factor is symmetric about normal incidence).
  BackscatterTerms terms(double grazing_deg) const;
  /// S_b (dB re 1 m^2 per m^2 per sr) at a grazing angle (degrees); no_return_sb_db for no return.
  double sb_db(double grazing_deg) const { return terms(grazing_deg).sb_db; }

 private:
  JacksonModel(const SedimentParams& p, double f, double c);
  SedimentParams params_;
  double frequency_hz_;
  double sound_speed_mps_;
  JacksonConstants c_;
};

/// The per-call exact form: builds the constants and evaluates one angle. Out-of-range inputs give
/// no_return_sb_db (callers that need the reason use JacksonModel::create).
double jackson_sb_db(const SedimentParams& params, double frequency_hz, double grazing_deg,
                     double sound_speed_mps = default_sound_speed_mps);

/// Shadowing function S(theta, s) with t = tan(theta)/s (Wagner, monostatic; jackson-model.md §3.5).
double shadowing(double tan_theta_over_s);

/// Logistic 1/(1 + e^x) without overflow for any finite x.
double logistic_weight(double x);

}  // namespace echotwin::core
