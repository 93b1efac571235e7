#include "core/acoustics/acoustics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace echotwin::core {

namespace {

double finite_or(double v, double fallback) { return std::isfinite(v) ? v : fallback; }

/// 2 J1(x)/x, with the x -> 0 limit.
double jinc(double x) {
  x = std::fabs(x);
  if (x < 1e-6) return 1.0 - x * x / 8.0;
  return 2.0 * std::cyl_bessel_j(1.0, x) / x;
}

}  // namespace

double mackenzie_sound_speed_mps(double t, double s, double d) {
  // Mackenzie (1981), eq. as in acoustics.md §1.2.
  const double ds = s - 35.0;
  const double c = 1448.96 + 4.591 * t - 5.304e-2 * t * t + 2.374e-4 * t * t * t + 1.340 * ds + 1.630e-2 * d +
                   1.675e-7 * d * d - 1.025e-2 * t * ds - 7.139e-13 * t * d * d * d;
  return finite_or(c, 1500.0);
}

double francois_garrison_db_per_km(double frequency_hz, double t, double s, double d, double ph) {
  // Francois & Garrison (1982) as restated in acoustics.md §1.3; f in kHz inside.
  const double f = frequency_hz / 1000.0;
  const double f2 = f * f;
  const double c = 1412.0 + 3.21 * t + 1.19 * s + 0.0167 * d;
  const double theta = 273.0 + t;
  // Boric acid relaxation.
  const double a1 = 8.86 / c * std::pow(10.0, 0.78 * ph - 5.0);
  const double f1 = 2.8 * std::sqrt(std::max(s, 0.0) / 35.0) * std::pow(10.0, 4.0 - 1245.0 / theta);
  // Magnesium sulphate relaxation.
  const double a2 = 21.44 * s / c * (1.0 + 0.025 * t);
  const double p2 = 1.0 - 1.37e-4 * d + 6.2e-9 * d * d;
  const double f_2 = 8.17 * std::pow(10.0, 8.0 - 1990.0 / theta) / (1.0 + 0.0018 * (s - 35.0));
  // Pure water viscosity.
  const double p3 = 1.0 - 3.83e-5 * d + 4.9e-10 * d * d;
  const double a3 = t <= 20.0 ? 4.937e-4 - 2.59e-5 * t + 9.11e-7 * t * t - 1.50e-8 * t * t * t
                              : 3.964e-4 - 1.146e-5 * t + 1.45e-7 * t * t - 6.5e-10 * t * t * t;
  const double alpha = a1 * f1 * f2 / (f1 * f1 + f2) + a2 * p2 * f_2 * f2 / (f_2 * f_2 + f2) + a3 * p3 * f2;
  return std::max(0.0, finite_or(alpha, 0.0));
}

double piston_directivity(double ka, double off_axis_rad) { return jinc(ka * std::sin(off_axis_rad)); }

namespace {
/// x with 2 J1(x)/x = 10^(-3/20), by bisection on the main lobe (monotone on (0, 3.83)).
double x_3db() {
  static const double x = [] {
    const double target = std::pow(10.0, -3.0 / 20.0);
    double lo = 0.1, hi = 3.8;
    for (int i = 0; i < 80; ++i) {
      const double mid = 0.5 * (lo + hi);
      (jinc(mid) > target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }();
  return x;
}
}  // namespace

double piston_ka_from_beam_width(double beam_width_deg) {
  const double w = std::clamp(finite_or(beam_width_deg, 10.0), 0.1, 179.0);
  return x_3db() / std::sin(w * std::numbers::pi / 360.0);
}

double piston_ka_from_diameter(double diameter_m, double frequency_hz, double sound_speed_mps) {
  return std::numbers::pi * diameter_m * frequency_hz / sound_speed_mps;
}

double piston_beam_width_deg(double ka) {
  const double s = x_3db() / ka;
  if (!(s < 1.0)) return 180.0;
  return 2.0 * std::asin(s) * 180.0 / std::numbers::pi;
}

double piston_directivity_index_db(double ka) { return 20.0 * std::log10(std::max(ka, 1e-6)); }

double piston_equivalent_beam_angle_sr(double ka) {
  // psi = 2 pi * integral_0^(pi/2) b^4 sin(theta) dtheta (baffled: no back radiation).
  const int n = 20000;
  const double h = (std::numbers::pi / 2) / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double th = (i + 0.5) * h;
    const double b = jinc(ka * std::sin(th));
    sum += b * b * b * b * std::sin(th);
  }
  return 2.0 * std::numbers::pi * sum * h;
}

double source_level_db(double power_w, double efficiency, double di_db) {
  return 170.8 + 10.0 * std::log10(std::max(power_w, 1e-12)) + 10.0 * std::log10(std::max(efficiency, 1e-12)) + di_db;
}

double transmission_loss_db(double range_m, double alpha_db_per_m) {
  return 20.0 * std::log10(std::max(range_m, 1e-3)) + alpha_db_per_m * range_m;
}

double ambient_noise_spectrum_db(double frequency_hz, double wind_speed_mps) {
  const double f = std::max(frequency_hz / 1000.0, 1e-3);
  const double w = std::max(wind_speed_mps, 0.0);
  const double wind = 50.0 + 7.5 * std::sqrt(w) + 20.0 * std::log10(f) - 40.0 * std::log10(f + 0.4);
  const double thermal = -15.0 + 20.0 * std::log10(f);
  return 10.0 * std::log10(std::pow(10.0, wind / 10.0) + std::pow(10.0, thermal / 10.0));
}

BeamPattern::BeamPattern(double ka, double floor_db) : ka_(ka) {
  // Fine enough for the narrowest beam the scene keys allow (1 deg): 0.005 deg steps to 180 deg.
  const std::size_t n = 36001;
  const double step = std::numbers::pi / static_cast<double>(n - 1);
  inv_step_ = 1.0 / step;
  const double floor = std::pow(10.0, floor_db / 10.0);
  table_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double th = static_cast<double>(i) * step;
    // Behind the baffle (theta > 90 deg) only the floor remains.
    double b4 = 0.0;
    if (th <= std::numbers::pi / 2) {
      const double b = jinc(ka * std::sin(th));
      b4 = b * b * b * b;
    }
    table_[i] = static_cast<float>(std::max(b4, floor));
  }
  const std::size_t nu = 40001;
  inv_step_u_ = static_cast<double>(nu - 1);
  by_u_.resize(nu);
  for (std::size_t i = 0; i < nu; ++i) {
    const double th = 2.0 * std::asin(static_cast<double>(i) / inv_step_u_);
    double b4 = 0.0;
    if (th <= std::numbers::pi / 2) {
      const double b = jinc(ka * std::sin(th));
      b4 = b * b * b * b;
    }
    by_u_[i] = static_cast<float>(std::max(b4, floor));
  }
}

}  // namespace echotwin::core
