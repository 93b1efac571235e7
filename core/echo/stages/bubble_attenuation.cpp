// Stage "bubble_attenuation" (L2, L3, with the scene's bubbles unless bubbles.attenuation is
// false): the two-way extinction of everything below (and inside) the near-surface bubble band
// (acoustics.md §1.14: wind-induced bubble layers attenuate strongly, Dalen & Løvik 1981), so the
// bottom echo under dense aeration weakens. docs/model.md "Bubble attenuation".
//
// The band's backscatter is dominated by bubbles near resonance, and for one bubble the extinction
// cross-section is its scattering cross-section times the ratio of its total damping to its
// radiation damping, sigma_e = sigma_s delta / delta_rad (Medwin & Clay 1998, Fundamentals of
// Acoustical Oceanography §8.2; Ainslie & Leighton 2011, JASA 130(5):3184). For an isotropic
// scatterer sigma_s = 4 pi sigma_bs, and at resonance delta_rad = k a_R, with a_R the Minnaert
// radius: k a_R = sqrt(3 gamma P0 / rho) / c (gamma = 1.4, P0 = 101325 Pa, rho = 1025 kg/m^3:
// 0.0136 at 1500 m/s, whatever the frequency). So the volume extinction coefficient is
//   beta_e(z) = s_v(z) 4 pi delta / (k a_R)   (m^-1; s_v = 10^(Sv / 10), the band's own Sv)
// and with s_v(z) = s_v0 exp(-z / L) (the band's profile, bubble_band.hpp) the slant path from the
// transducer at z_t to depth z passes an extinction of
//   E(z) = 4 pi delta / (k a_R) s_v0 L (exp(-z_t / L) - exp(-z / L)) / cos(axis)
// each way: the echo from depth z is multiplied by exp(-2 E(z)). At Sv0 = -50 dB (a 10 m/s wind)
// that is 0.01 dB; at -20 dB (dense aeration) 10 dB two-way below a 2.5 m draft with L = 3 m.

#include <algorithm>

#include "core/echo/stages/bubble_band.hpp"

namespace echotwin::core::stages {

namespace {

/// k a at the Minnaert resonance near the surface (adiabatic air): sqrt(3 gamma P0 / rho) / c.
double resonant_ka(double c_mps) { return std::sqrt(3.0 * 1.4 * 101325.0 / 1025.0) / c_mps; }

class BubbleAttenuationStage final : public PingStage {
 public:
  void run(PingJob& j) const override {
    const auto& bc = *j.config.phenomena.bubbles;
    const BubbleBand band = bubble_band(j.config);
    Work& w = j.w;
    const double sv0 = db_to_lin(band.surface_sv_db);
    const double l_m = band.e_folding_m;
    const double ratio = 4.0 * pi * std::max(0.0, bc.damping) / resonant_ka(w.c_true);
    const double top = std::exp(-std::max(0.0, j.zt) / l_m);
    for (std::size_t k = 0; k < w.n; ++k) {
      double a, b;
      const double r = w.cell_true(k, a, b);
      const double z = std::max(0.0, j.zt + r * j.cos_v);
      const double e = ratio * sv0 * l_m * std::max(0.0, top - std::exp(-z / l_m)) / j.cos_v;
      const double t2 = std::exp(-2.0 * e);
      w.echo[k] *= t2;
      if (!j.coherent_part.empty()) j.coherent_part[k] *= t2;
    }
  }
};

}  // namespace

std::unique_ptr<PingStage> make_bubble_attenuation_stage(const StageContext&) {
  return std::make_unique<BubbleAttenuationStage>();
}

}  // namespace echotwin::core::stages
