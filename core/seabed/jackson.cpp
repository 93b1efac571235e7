#include "core/seabed/jackson.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace echotwin::core {

namespace {

constexpr double pi = std::numbers::pi;
constexpr double deg = pi / 180.0;
constexpr double inv_sqrt_pi = 1.0 / 1.7724538509055160273;  // 1/sqrt(pi)

// 3-point Gauss-Hermite rule (weight exp(-x^2)): nodes 0, +-sqrt(3/2); weights 2 sqrt(pi)/3, sqrt(pi)/6.
// We use the constants as jackson-model.md §3.5 prints them (1.224745, 1.181636, 0.295410), as its golden
// values (§7) were computed with them; the exact ones (1.2247449, 1.1816359, 0.2954090) move sigma_cr and
// sigma_v by <= 3e-6 relative (1e-5 dB), below anything physical but above the goldens' 1e-6.
constexpr double gh_node = 1.224745;
constexpr double gh_w0 = 1.181636;
constexpr double gh_w1 = 0.295410;

// Large-roughness constants of the seed's eqs. (reading R1, jackson-model.md §3.7), degrees.
constexpr double theta_r_deg = 7.0;
constexpr double delta_theta_deg = 0.5;
// Cross sections are kept below this before blending, so weight x term never sees inf x 0.
constexpr double term_cap = 1e30;
const double ln_term_cap = std::log(term_cap);

double log_add_exp(double x, double y) {
  const double m = std::max(x, y);
  if (m == -std::numeric_limits<double>::infinity()) return m;
  return m + std::log1p(std::exp(std::min(x, y) - m));
}

double capped_exp(double ln_v) { return std::exp(std::min(ln_v, ln_term_cap)); }

/// sqrt(kappa^2 - cos^2 theta) with Im >= 0 (and then Re >= 0, since Im(kappa^2) = 2 delta/nu^2 >= 0).
/// Written out rather than std::sqrt so a signed zero can never select the other branch
/// (jackson-model.md §6 "Complex root for P").
std::complex<double> vertical_wavenumber(double kappa2_re, double kappa2_im, double cos2) {
  const double x = kappa2_re - cos2;
  const double y = kappa2_im;  // >= 0
  const double mod = std::hypot(x, y);
  if (mod == 0.0) return {0.0, 0.0};
  if (x >= 0.0) {
    const double re = std::sqrt(0.5 * (mod + x));
    return {re, y / (2.0 * re)};
  }
  const double im = std::sqrt(0.5 * (mod - x));
  return {y / (2.0 * im), im};
}

struct LocalTerms {
  double sigma_pr = 0.0;
  double sigma_v0 = 0.0;
  std::complex<double> p;
  std::complex<double> r;
};

}  // namespace

double logistic_weight(double x) {
  if (x >= 0.0) {
    const double e = std::exp(-x);
    return e / (1.0 + e);
  }
  return 1.0 / (1.0 + std::exp(x));
}

double shadowing(double t) {
  // S = (1 - exp(-2Q)) / (2Q), Q(t) = [exp(-t^2)/sqrt(pi) - t erfc(t)] / (4t)  (jackson-model.md §3.5).
  if (!(t > 0.0)) return 0.0;  // theta = 0 (or NaN): no illuminated facets
  // For t > 8, Q < 1e-30: S = 1 - Q to double precision. This also covers theta = 90 deg (tan ~ 1e16).
  if (t > 8.0) return 1.0;
  // As t -> 0, Q ~ 1/(4 sqrt(pi) t) and S ~ 2 sqrt(pi) t; below 1e-150 use that limit (4t underflows later).
  if (t < 1e-150) return 2.0 / inv_sqrt_pi * t;
  // The bracket cancels by at most ~1/(2 t^2) relative at t <= 8 (lose < 3 digits): no erfcx needed.
  const double q = (std::exp(-t * t) * inv_sqrt_pi - t * std::erfc(t)) / (4.0 * t);
  if (q < 1e-12) return 1.0 - q;
  return -std::expm1(-2.0 * q) / (2.0 * q);
}

JacksonModel::JacksonModel(const SedimentParams& p, double f, double c)
    : params_(p), frequency_hz_(f), sound_speed_mps_(c) {
  const double rho = p.density_ratio;
  const double nu = p.sound_speed_ratio;
  const double delta = p.loss_parameter;
  const double gamma = p.spectral_exponent;
  const double w2 = p.spectral_strength_cm4;  // cm^4 at h0 = 1 cm, so h0^gamma = 1

  // k in cm^-1: mixing m^-1 with w2 in cm^4 biases sigma_pr by +15 dB (jackson-model.md §1).
  c_.k_per_cm = 2.0 * pi * f / c / 100.0;
  const double k = c_.k_per_cm;
  const double al = gamma / 2.0 - 1.0;
  c_.alpha = al;

  // a, b of the Kirchhoff closed form (Mourad & Jackson), in logs so gamma -> 2+ (1/alpha -> inf)
  // stays finite (jackson-model.md §3.4, §6).
  c_.ln_a = 2.0 * al *
            (std::log(8.0 * al * al) + std::lgamma(0.5 + 1.0 / (2.0 * al)) - std::lgamma(0.5) -
             std::lgamma(1.0 / (2.0 * al)) - std::lgamma(1.0 / al));
  c_.ln_b = (1.0 + al) / (2.0 * al) * c_.ln_a + std::lgamma(1.0 / al) - std::log(2.0 * al);
  c_.a = std::exp(c_.ln_a);
  c_.b = std::exp(c_.ln_b);

  // C_h^2 = 2 pi w2 Gamma(2 - alpha) 2^(-2 alpha) / (h0^gamma alpha (1 - alpha) Gamma(1 + alpha)).
  const double ln_ch2 = std::log(2.0 * pi * w2) + std::lgamma(2.0 - al) - 2.0 * al * std::numbers::ln2 -
                        std::log(al) - std::log1p(-al) - std::lgamma(1.0 + al);
  c_.ch2 = std::exp(ln_ch2);
  // q_c = C_h^2 2^(1 - 2 alpha) k^(2 (1 - alpha)).
  c_.ln_qc = ln_ch2 + (1.0 - 2.0 * al) * std::numbers::ln2 + 2.0 * (1.0 - al) * std::log(k);
  c_.qc = std::exp(c_.ln_qc);

  // s^2 = (2 pi w2 / h0^gamma)^(1/alpha) (k^2/alpha)^((1 - alpha)/alpha) / (2 (1 - alpha))  [reading C,
  // jackson-model.md §3.3]: the slope variance below the cutoff where the small-scale rms height is 1/(sqrt2 k).
  const double ln_s2 = std::log(2.0 * pi * w2) / al + (1.0 - al) / al * std::log(k * k / al) -
                       std::log(2.0 * (1.0 - al));
  c_.s2 = std::exp(std::min(ln_s2, 700.0));
  c_.s = std::clamp(std::exp(0.5 * std::clamp(ln_s2, -1400.0, 1400.0)), min_slope, max_slope);
  c_.theta_s_deg = std::atan(c_.s) / deg;

  // Kirchhoff hand-over, seed-literal reading: C4 = [1000^(1/(1+alpha)) a q_c^2]^(1/alpha),
  // cos theta_kdB = (4 + 1/C4)^(-1/4) = C4^(1/4) (1 + 4 C4)^(-1/4) (no overflow as C4 -> 0).
  const double ln_c4 = (std::log(1000.0) / (1.0 + al) + c_.ln_a + 2.0 * c_.ln_qc) / al;
  c_.c4 = std::exp(std::clamp(ln_c4, -745.0, 709.0));
  const double ln_1p4c4 = ln_c4 > 0.0 ? ln_c4 + std::log(4.0) + std::log1p(0.25 * std::exp(-ln_c4))
                                      : std::log1p(4.0 * std::exp(ln_c4));
  c_.cos_theta_kdb = std::exp(0.25 * (ln_c4 - ln_1p4c4));
  c_.theta_kdb_deg = std::acos(std::min(c_.cos_theta_kdb, 1.0)) / deg;

  const std::complex<double> kappa = std::complex<double>(1.0, delta) / nu;
  c_.r90 = (rho - kappa) / (rho + kappa);

  // theta_c = acos(1/nu) for nu > 1.001, else acos(1/1.001) = 2.5613 deg: continuous at 1.001.
  constexpr double nu_c_min = 1.001;
  c_.theta_c_deg = std::acos(1.0 / std::max(nu, nu_c_min)) / deg;

  // f(y) = 1/(1 + e^y), y = (theta_s - theta_r)/dtheta: the large-roughness term takes over past ~7 deg.
  c_.f_y = logistic_weight((c_.theta_s_deg - theta_r_deg) / delta_theta_deg);

  // sigma_1 = 0.04682 s^1.25 nu^3.25 [1 - 2/((rho nu)^2 + 1)]^2 / (1 + 3.54 theta_s/theta_c)  (R1).
  const double rn2 = (rho * nu) * (rho * nu);
  const double refl = 1.0 - 2.0 / (rn2 + 1.0);
  c_.sigma1 = 0.04682 * std::pow(c_.s, 1.25) * std::pow(nu, 3.25) * refl * refl /
              (1.0 + 3.54 * c_.theta_s_deg / c_.theta_c_deg);
}

Result<JacksonModel, ParamRangeError> JacksonModel::create(const SedimentParams& params, double frequency_hz,
                                                           double sound_speed_mps) {
  if (auto e = check_params(params)) return *e;
  if (auto e = check_frequency_hz(frequency_hz)) return *e;
  if (auto e = check_sound_speed_mps(sound_speed_mps)) return *e;
  return JacksonModel(params, frequency_hz, sound_speed_mps);
}

namespace {

/// Perturbation and volume kernels at one local grazing angle (radians, in (0, pi/2]).
LocalTerms local_terms(const SedimentParams& p, const JacksonConstants& c, double phi) {
  const double rho = p.density_ratio;
  const double nu = p.sound_speed_ratio;
  const double delta = p.loss_parameter;
  const double k = c.k_per_cm;
  const double sn = std::sin(phi);
  const double cs = std::cos(phi);
  const double cos2 = cs * cs;
  // kappa^2 = (1 + i delta)^2 / nu^2 built from its parts (signed zeros cannot flip the root).
  const double kappa2_re = (1.0 - delta * delta) / (nu * nu);
  const double kappa2_im = 2.0 * delta / (nu * nu);
  LocalTerms t;
  t.p = vertical_wavenumber(kappa2_re, kappa2_im, cos2);
  const std::complex<double> den = rho * sn + t.p;  // Re > 0 for phi > 0: never zero
  t.r = (rho * sn - t.p) / den;
  // sin/|rho sin + P| lies in (0, 1/rho] (Re P >= 0): using the ratio keeps sin^4/|den|^4 from
  // underflowing to 0/0 at grazing angles of 1e-300 deg on a lossless nu = 1 bed, where P -> 0.
  const double ratio = sn / std::abs(den);
  const double ratio4 = (ratio * ratio) * (ratio * ratio);

  // sigma_pr = 4 k^4 sin^4 |Y|^2 W(K), Y = [(rho-1)^2 cos^2 + rho^2 - kappa^2] / (rho sin + P)^2,
  // K = sqrt(4 k^2 cos^2 + (k/10)^2), W = w2 / (h0 K)^gamma  (jackson-model.md §3.5).
  const std::complex<double> ynum((rho - 1.0) * (rho - 1.0) * cos2 + rho * rho - kappa2_re, -kappa2_im);
  const double kk2 = 4.0 * k * k * cos2 + 0.01 * k * k;  // (k/10)^2 keeps W finite at 90 deg
  const double ln_w = std::log(p.spectral_strength_cm4) - 0.5 * p.spectral_exponent * std::log(kk2);
  t.sigma_pr = 4.0 * (k * k) * (k * k) * ratio4 * std::norm(ynum) * capped_exp(ln_w);

  // sigma_v0 = 5 delta sigma2 |1 - R^2|^2 sin^2 / (nu ln10 |P|^2 Im P). With 2 Re P Im P = Im kappa^2 =
  // 2 delta / nu^2 and |1 - R^2|^2 sin^2 / |P|^2 = 16 rho^2 sin^4 / |rho sin + P|^4 this is
  //   80 sigma2 nu rho^2 sin^4 Re P / (ln10 |rho sin + P|^4),
  // algebraically identical and free of the 0/0 at delta = 0 (jackson-model.md §6 "Tiny delta").
  t.sigma_v0 = 80.0 * p.volume_parameter * nu * rho * rho * ratio4 * t.p.real() / std::numbers::ln10;
  return t;
}

/// Folds a local grazing angle into (0, pi/2]; returns false for a facet turned away (contributes 0).
bool fold_local_angle(double& phi) {
  if (phi > pi / 2.0) phi = pi - phi;
  return phi > 0.0;
}

double to_db(double sigma) { return sigma >= min_sigma ? 10.0 * std::log10(sigma) : no_return_sb_db; }

}  // namespace

BackscatterTerms JacksonModel::terms(double grazing_deg) const {
  BackscatterTerms out;
  out.grazing_deg = grazing_deg;
  out.f_y = c_.f_y;
  double g = grazing_deg;
  if (!(g > 0.0 && g < 180.0)) return out;  // no return (also NaN)
  if (g > 90.0) g = 180.0 - g;
  const double theta = g * deg;
  if (!(theta > 0.0)) return out;  // a subnormal angle underflows to 0 rad
  const double sn = std::sin(theta);
  const double cs = std::abs(std::cos(theta));  // |cos|: pow of a rounding-negative cos would be NaN

  const LocalTerms centre = local_terms(params_, c_, theta);
  out.p = centre.p;
  out.r = centre.r;
  out.sigma_pr = centre.sigma_pr;

  // Kirchhoff: b q_c |R90|^2 / (8 pi [cos^(4 alpha) + a q_c^2 sin^4]^((1+alpha)/(2 alpha))), in logs.
  const double al = c_.alpha;
  const double ln_bracket = log_add_exp(4.0 * al * std::log(cs), c_.ln_a + 2.0 * c_.ln_qc + 4.0 * std::log(sn));
  const double ln_kr = c_.ln_b + c_.ln_qc + std::log(std::norm(c_.r90)) - std::log(8.0 * pi) -
                       (1.0 + al) / (2.0 * al) * ln_bracket;
  out.sigma_kr = capped_exp(ln_kr);

  // Shadowing and the 3-point slope average over theta -+ 1.2247 atan(s).
  out.shadow = shadowing(std::tan(theta) / c_.s);
  const double dn = gh_node * std::atan(c_.s);
  double f_pr = gh_w0 * centre.sigma_pr;
  double f_v = gh_w0 * centre.sigma_v0;
  for (const double sign : {-1.0, 1.0}) {
    double phi = theta + sign * dn;
    if (!fold_local_angle(phi)) continue;
    const LocalTerms lt = local_terms(params_, c_, phi);
    f_pr += gh_w1 * lt.sigma_pr;
    f_v += gh_w1 * lt.sigma_v0;
  }
  out.sigma_cr = out.shadow * inv_sqrt_pi * f_pr;
  out.sigma_v = out.shadow * inv_sqrt_pi * f_v;

  // f(x) = 1/(1 + e^x), x = 80 (cos theta - cos theta_kdB).
  out.f_x = logistic_weight(80.0 * (cs - c_.cos_theta_kdb));
  out.sigma_mr = out.f_x * out.sigma_kr + (1.0 - out.f_x) * out.sigma_cr;

  // Large roughness (R1): sigma_1 sin^m / fact + 0.0260 |R90|^2 sigma_2, fact = 1 + 0.81 theta_c^2/theta^2,
  // sigma_2 = s^-2 [1 + (theta - 90)^2 / (2.6 theta_s^2)]^-1.9 / fact, m = 0.726^(1/3); degrees.
  const double fact = 1.0 + 0.81 * (c_.theta_c_deg * c_.theta_c_deg) / (g * g);
  const double m = std::cbrt(0.726);
  const double dg = g - 90.0;
  const double lobe = std::pow(1.0 + dg * dg / (2.6 * c_.theta_s_deg * c_.theta_s_deg), -1.9);
  out.sigma_lr = c_.sigma1 * std::pow(sn, m) / fact + 0.0260 * std::norm(c_.r90) * lobe / (c_.s * c_.s * fact);

  out.sigma_interface = std::min(c_.f_y * out.sigma_mr + (1.0 - c_.f_y) * out.sigma_lr, max_sigma);
  out.sigma_volume = std::min(out.sigma_v, max_sigma);
  const double total = std::min(out.sigma_interface + out.sigma_volume, max_sigma);
  out.has_return = total >= min_sigma;
  out.sb_db = to_db(total);
  out.interface_db = to_db(out.sigma_interface);
  out.volume_db = to_db(out.sigma_volume);
  out.core_sb_db = to_db(std::min(out.sigma_mr + out.sigma_v, max_sigma));
  return out;
}

double jackson_sb_db(const SedimentParams& params, double frequency_hz, double grazing_deg, double sound_speed_mps) {
  auto m = JacksonModel::create(params, frequency_hz, sound_speed_mps);
  if (!m) return no_return_sb_db;
  return m->sb_db(grazing_deg);
}

}  // namespace echotwin::core
