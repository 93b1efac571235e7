// Stage "speckle" (L2 with the scene's speckle, and always at L3): range-correlated Rayleigh or K
// speckle fixed in the world, and the noise's per-ping exponential draws (acoustics.md §1.11).
//
// Speckle (acoustics.md §1.11): complex Gaussian nodes one pulse length apart along the beam,
// interpolated (and renormalised) to the samples, so the intensity is exponential with mean 1 and
// correlated over a pulse length; K: times a Gamma(nu, 1/nu) texture on the same nodes
// (texture_of). The
// nodes belong to the world, not to the ping: they are fixed per cell of a horizontal grid of
// about one footprint diameter (speckle_cell_m) under the footprint's centre, and per depth
// along the beam (so heave does not reshuffle them), drawn from the engine's seed by a hash.
// The footprint's position is blended bilinearly between the four surrounding cells with
// amplitude weights sqrt(w) (sum w = 1 keeps the field CN(0, 1)): a stationary ship sees the same
// speckle ping after ping; moving a footprint decorrelates it, as a new patch of seabed does
// (acoustics.md §1.11). Noise gets independent exponential draws per sample (it is not the
// world's). L3's coherent bottom has its own speckle (fixed on the seabed, bottom_coherent).
// L3: the multiples, layers, fish and bubbles are drawn from the mean as at L2 and need the same
// speckle (a layer's speckle is what the EK60 recording's 6.1 dB was measured on); the coherent
// bottom has its own, so it is taken out while the rest is speckled and put back after.

#include <algorithm>
#include <array>
#include <complex>

#include <boost/math/special_functions/gamma.hpp>

#include "core/echo/stages/ping_job.hpp"

namespace echotwin::core::stages {

namespace {

/// The four speckle cells around the footprint's centre with their bilinear weights.
struct SpeckleCell {
  long long ix = 0, iy = 0;
  double weight = 0.0;     ///< bilinear weight (sums to 1)
  double amplitude = 0.0;  ///< sqrt(weight)
};

/// Speckle cell size (m): the -3 dB footprint's diameter 2 H tan(theta/2) (at least 0.5 m),
/// rounded to a power of sqrt 2 so that a slowly changing depth does not rescale the grid under
/// a ship a thousand kilometres from its origin (it changes only where the depth crosses a step,
/// which reshuffles the speckle once, as moving a footprint would).
double speckle_cell_m(double depth_m, double beam_width_deg) {
  const double d = std::max(0.5, 2.0 * std::max(0.0, depth_m) * std::tan(std::clamp(beam_width_deg, 1.0, 90.0) * 0.5 * deg));
  return std::pow(std::sqrt(2.0), std::round(std::log2(d) * 2.0));
}

std::array<SpeckleCell, 4> speckle_cells(const PingInput& in, const Geometry& g, double beam_width_deg) {
  // Footprint centre: the transducer plus the beam axis's horizontal offset at the seabed.
  const double h = g.has_seabed ? g.depth_below_transducer_m : 50.0;
  const double lat = std::clamp(finite_or(in.transducer.lat_deg, 0.0), -89.0, 89.0);
  const double lon = finite_or(in.transducer.lon_deg, 0.0);
  constexpr double m_per_deg = 6371000.0 * 3.14159265358979323846 / 180.0;
  const double axis_z = std::max(0.05, g.axis[2]);
  const double north = lat * m_per_deg + h * g.axis[0] / axis_z;
  const double east = lon * m_per_deg * std::cos(lat * deg) + h * g.axis[1] / axis_z;
  const double cell = speckle_cell_m(h, beam_width_deg);
  const double u = east / cell, v = north / cell;
  const double fu = u - std::floor(u), fv = v - std::floor(v);
  const auto ix = static_cast<long long>(std::floor(u)), iy = static_cast<long long>(std::floor(v));
  std::array<SpeckleCell, 4> c{};
  const double wts[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
  for (int i = 0; i < 4; ++i) {
    c[static_cast<std::size_t>(i)] = {ix + (i & 1), iy + (i >> 1), wts[i], std::sqrt(wts[i])};
  }
  return c;
}

struct SpeckleDraw {
  std::complex<double> z;  ///< CN(0, 1)
  double texture_g = 0.0;  ///< N(0, 1), turned into the K texture after blending (texture_of)
};

/// Gamma(nu, 1/nu) texture (mean 1, variance 1/nu) from a standard normal g by the exact inverse
/// of the Gamma CDF at Phi(g): the texture keeps its law (and so the K speckle its mean intensity)
/// for every shape the scene allows (nu >= 0.05). The Wilson-Hilferty cube used before (Wilson &
/// Hilferty 1931) is close for nu >= 1 but, clipped at zero, lost 1.2-3.3 dB of mean for nu < 0.3.
/// Blending cells' normals with sqrt weights keeps N(0, 1), so the texture keeps its law.
double texture_of(double g, double nu) {
  if (!std::isfinite(g)) return 1.0;
  // The upper tail through Q for g > 0 keeps 1 - Phi(g) accurate out to g ~ 8.
  namespace bp = boost::math::policies;
  using quiet = bp::policy<bp::domain_error<bp::ignore_error>, bp::overflow_error<bp::ignore_error>,
                           bp::evaluation_error<bp::ignore_error>>;  // a ping never throws
  const double x = g <= 0.0 ? boost::math::gamma_p_inv(nu, 0.5 * std::erfc(-g / std::numbers::sqrt2), quiet())
                            : boost::math::gamma_q_inv(nu, 0.5 * std::erfc(g / std::numbers::sqrt2), quiet());
  return std::isfinite(x) ? std::max(0.0, x) / nu : 1.0;
}

/// The world's speckle node (cell ix, iy; node j along the beam) for a seed: a pure function.
SpeckleDraw speckle_draw(std::uint64_t seed, long long ix, long long iy, long j, bool k_dist) {
  const std::uint64_t hsh = splitmix64(world_cell_hash(seed, 0x5eccb1e5eedULL, ix, iy) ^ static_cast<std::uint64_t>(j));
  const double u1 = open_unit_of(hsh);
  const std::uint64_t h2 = splitmix64(hsh);
  const double u2 = unit_of(h2);
  // Box-Muller: |z|^2 = -ln u1 is exponential with mean 1; the phase is uniform.
  const double rad = std::sqrt(-std::log(u1));
  SpeckleDraw d;
  d.z = std::polar(rad, 2.0 * pi * u2);
  if (k_dist) {
    const std::uint64_t h3 = splitmix64(h2);
    d.texture_g = normal_of(h3, splitmix64(h3));
  }
  return d;
}

class SpeckleStage final : public PingStage {
 public:
  explicit SpeckleStage(std::uint64_t seed) : seed_(seed) {}

  void run(PingJob& j) const override {
    const EchoConfig& config = j.config;
    const PingInput& in = j.in;
    const ChannelSettings& ch = j.ch;
    const Geometry& g = j.g;
    Work& w = j.w;
    const std::size_t n = w.n;
    const double zt = j.zt, cos_v = j.cos_v;
    const std::vector<double>& coherent_part = j.coherent_part;
    ShipRng& rng = j.rng;
    if (!coherent_part.empty())
      for (std::size_t k = 0; k < n; ++k) w.echo[k] = std::max(0.0, w.echo[k] - coherent_part[k]);
    {
      {
        const double node_m = std::max(w.pulse_m, 1e-3);
        const auto cells = speckle_cells(in, g, ch.beam_width_deg);
        const bool k_dist = config.phenomena.speckle && config.phenomena.speckle->k_distributed;
        const double nu = k_dist ? std::max(0.05, config.phenomena.speckle->k_shape) : 1.0;
        // Node j lies at depth (zt + j * node_m * cos_v) below the surface... as an index on the
        // earth-fixed grid of node_m steps of (zt / cos_v + r): the slant range from the surface.
        const double origin = std::max(0.0, zt) / cos_v;
        const double r_first = w.start_dev_m * w.true_per_dev;
        const long j0 = static_cast<long>(std::floor((origin + r_first) / node_m));
        const double span = static_cast<double>(n) * w.step_dev_m * w.true_per_dev;
        const std::size_t nodes = static_cast<std::size_t>(std::ceil(span / node_m)) + 3;
        std::vector<std::complex<double>> z(nodes);
        std::vector<double> tex(k_dist ? nodes : 0);
        std::vector<char> made(nodes, 0);
        auto node = [&](std::size_t i) {
          if (!made[i]) {
            std::complex<double> v{0.0, 0.0};
            double t = 0.0;
            for (const auto& c : cells) {
              const auto d = speckle_draw(seed_, c.ix, c.iy, j0 + static_cast<long>(i), k_dist);
              v += c.amplitude * d.z;
              t += c.amplitude * d.texture_g;
            }
            z[i] = v;
            if (k_dist) tex[i] = texture_of(t, nu);
            made[i] = 1;
          }
        };
        for (std::size_t k = 0; k < n; ++k) {
          if (w.echo[k] == 0.0) continue;
          const double x = (origin + r_first + static_cast<double>(k) * w.step_dev_m * w.true_per_dev) / node_m - static_cast<double>(j0);
          const std::size_t i = std::min(static_cast<std::size_t>(std::max(0.0, x)), nodes - 2);
          const double f = std::clamp(x - static_cast<double>(i), 0.0, 1.0);
          node(i);
          node(i + 1);
          const std::complex<double> v = (1.0 - f) * z[i] + f * z[i + 1];
          const double norm = (1.0 - f) * (1.0 - f) + f * f;
          double inten = std::norm(v) / norm;
          if (k_dist) inten *= (1.0 - f) * tex[i] + f * tex[i + 1];
          w.echo[k] *= inten;
        }
      }
      if (!coherent_part.empty())
        for (std::size_t k = 0; k < n; ++k) w.echo[k] += coherent_part[k];
      for (std::size_t k = 0; k < n; ++k) w.noise[k] *= exp1(rng);
    }

  }

 private:
  std::uint64_t seed_;  ///< the world's seed: the speckle nodes
};

}  // namespace

std::unique_ptr<PingStage> make_speckle_stage(const StageContext& ctx) { return std::make_unique<SpeckleStage>(ctx.seed); }

}  // namespace echotwin::core::stages
