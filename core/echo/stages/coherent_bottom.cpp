// Stage "coherent_bottom" (L3): the seabed as point scatterers fixed in the world, summed
// coherently over the footprint (docs/model.md "L3's seabed"); the reference L1 and L2 are checked
// against. Its intensity is kept apart in the job (coherent_part) so that the speckle stage lays
// L2's speckle on the rest of the echo only.

#include <algorithm>
#include <complex>

#include "core/echo/stages/bottom_kernel.hpp"

namespace echotwin::core::stages {

namespace {

/// L3's earth-fixed seabed grid as one ping sees it (bottom_coherent). Horizontal positions are
/// on the sinusoidal projection north = R lat, east = R lon cos(lat) (R = 6371 km): equal-area, so
/// a cell of side s holds s^2 of seabed wherever it lies, and a point on the earth keeps its grid
/// coordinates whatever the ship's position.
struct SeabedGrid {
  int level = 0;                       ///< cell side = sqrt(2)^level (m)
  double cell_m = 1.0;
  long per_cell = 1;                   ///< scatterers per cell
  double area_per_scatterer_m2 = 1.0;  ///< seabed (plane) area each scatterer stands for
  double n0_m = 0.0, e0_m = 0.0;       ///< the transducer on the grid
  double shear_per_m = 0.0;            ///< tan(lat) / R: east offset = (E - e0) + E shear dn
};

/// The grid for a ping: the cell is the footprint's diameter rounded to a power of sqrt 2 (as
/// speckle_cell_m, so a slowly changing depth does not rescale it), and the number per cell spreads
/// `budget` scatterers over the plane within r_end of the transducer (the disc bottom_coherent
/// sums), so the cost stays the budget's whatever the tilt. Scatterer j of a cell is the same
/// whatever the count (seabed_scatterer), so when roll or heave change the disc's size a cell gains
/// or loses its last few scatterers instead of being reshuffled.
SeabedGrid seabed_grid(const PingInput& in, const Geometry& g, double footprint_d_m, double r_end_m, int budget) {
  constexpr double earth_r = 6371000.0;
  SeabedGrid s;
  s.level = static_cast<int>(std::lround(2.0 * std::log2(std::max(0.5, footprint_d_m))));
  s.cell_m = std::pow(std::sqrt(2.0), s.level);
  const double p = g.perpendicular_m;
  const double cos_beta = g.normal[2];  // >= cos 80 deg (geometry_of)
  const double area_h = std::max(1e-9, pi * (r_end_m * r_end_m - p * p) * cos_beta);
  s.per_cell = std::max(1L, std::lround(std::min(static_cast<double>(budget), budget * s.cell_m * s.cell_m / area_h)));
  s.area_per_scatterer_m2 = s.cell_m * s.cell_m / (static_cast<double>(s.per_cell) * cos_beta);
  const double lat = std::clamp(finite_or(in.transducer.lat_deg, 0.0), -89.0, 89.0) * deg;
  const double lon = std::remainder(finite_or(in.transducer.lon_deg, 0.0), 360.0) * deg;
  s.n0_m = earth_r * lat;
  s.e0_m = earth_r * lon * std::cos(lat);
  s.shear_per_m = std::tan(lat) / earth_r;
  return s;
}

std::uint64_t seabed_cell_hash(std::uint64_t seed, int level, long long ix, long long iy) {
  std::uint64_t hsh = splitmix64(seed ^ 0x13c0e5ea7b0770ULL);
  hsh = splitmix64(hsh ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(level)));
  hsh = splitmix64(hsh ^ static_cast<std::uint64_t>(ix));
  return splitmix64(hsh ^ static_cast<std::uint64_t>(iy));
}

struct SeabedScatterer {
  double u_east = 0.0, u_north = 0.0;  ///< position inside the cell, [0, 1)
  std::uint64_t next = 0;              ///< the rest of its hash (seabed_relief)
};

/// Scatterer j of a cell: a pure function of the cell's hash and j, so a cell with one more
/// scatterer keeps the first ones.
SeabedScatterer seabed_scatterer(std::uint64_t cell_hash, long j) {
  const std::uint64_t h1 = splitmix64(cell_hash + static_cast<std::uint64_t>(j) * 0x9e3779b97f4a7c15ULL);
  const std::uint64_t h2 = splitmix64(h1);
  return {unit_of(h1), unit_of(h2), h2};
}

/// The scatterer's relief height in units of the relief's rms: N(0, 1) by Box-Muller.
double seabed_relief(const SeabedScatterer& s) {
  const std::uint64_t h3 = splitmix64(s.next);
  return normal_of(h3, splitmix64(h3));
}

class CoherentBottomStage final : public PingStage {
 public:
  explicit CoherentBottomStage(std::uint64_t seed) : seed_(seed) {}
  void run(PingJob& j) const override {
    if (!j.g.has_seabed) return;
    sum(j.config, j.in, j.g, j.w);
    j.coherent_part = j.w.echo;  // its speckle is its own; the rest gets L2's (speckle stage)
  }

 private:
  void sum(const EchoConfig& config, const PingInput& in, const Geometry& g, Work& w) const;
  std::uint64_t seed_;  ///< the world's seed: the seabed's scatterers
};

// L3: point scatterers fixed on the seabed, each with the amplitude that makes its expected
// intensity the L1 kernel's share of the area it stands for: a^2 = sigma_b b^4 r^-4 10^(-2 alpha
// r/10) dA. Each adds its complex envelope (matched to L1's pulse, transducer rise and receiver,
// below) with the carrier phase 2 k (r - P) (phase relative to the plane's foot, in double,
// acoustics.md §3.2) on a fine grid; |.|^2 of the sum is cell-averaged.
//
// The scatterers belong to the world, not to the ping (as L2's speckle nodes do): they sit in the
// cells of an earth-fixed horizontal grid (seabed_grid), each cell's positions and relief heights
// drawn from a hash of the engine's seed and the cell's index (seabed_scatterer), never from the
// ship's generator. Only their heights and what the ship sees of them come from the ping: each
// stands on the ping's seabed plane (chart depth under the ship and slope) at its fixed horizontal
// position, so slope, roll, pitch, heave and the beam's tilt enter through each scatterer's slant
// range, incidence and off-axis angle. A stationary ship sees the same echo ping after ping; a
// moving one sees its speckle change once the two-way paths change by a fraction of a wavelength,
// after about lambda / (4 sin theta) at the beam's edge (half the transducer's aperture), as a
// coherent return does (docs/model.md "L3's seabed").
void CoherentBottomStage::sum(const EchoConfig& config, const PingInput& in, const Geometry& g, Work& w) const {
  const double p = g.perpendicular_m;
  const double tilt_deg = std::min(g.tilt_rad / deg, 90.0);
  const double lim_deg = std::min(88.0, tilt_deg + 3.0 * w.ct->beam_width_deg + 2.0);
  double a0, b0, a1, b1;
  w.cell_true(0, a0, b0);
  w.cell_true(w.n - 1, a1, b1);
  if (p >= b1) return;
  const double r_end = std::min(p / std::cos(lim_deg * deg), b1 + w.pulse_m);
  if (!(r_end > p)) return;
  // A sample no longer than the pulse is the complex envelope at the sample's centre, as a digital
  // receiver takes it (the fine grid is then the sample grid); averaging |envelope|^2 over such a
  // cell would fill the speckle's fades and lower its dB spread. A longer cell (a long range scale)
  // averages the intensity over a fine grid of a pulse / 8, as a display integrating its cell does.
  const double cell_m = b0 - a0;
  const bool point_samples = cell_m <= w.pulse_m;
  const double h = point_samples ? cell_m : std::min(w.pulse_m / 8.0, 0.25 * cell_m);
  // The fine grid starts before P by the envelope's reach (below), so the echo's foot is kept.
  const double lr = std::sqrt(w.rise_m * w.rise_m + w.receiver_m * w.receiver_m), o = 0.5 * w.receiver_m;
  // Seabed relief as in bottom_mean: each scatterer sits at a height sigma * (its fixed N(0, 1)).
  const double footprint_d = 2.0 * p * std::tan(std::min(0.5 * w.ct->beam_width_deg, 80.0) * deg);
  const double sigma_rel = config.seabed_relief_scale * relief_rms_m(w.sed->roughness_gamma, w.sed->roughness_w2_cm4, footprint_d);
  double g0 = p - lr - h - 4.0 * sigma_rel;
  if (point_samples) {
    // Fine cell centres on the sample centres: sample 0's cell starts at a0.
    g0 = a0 + std::floor((g0 - a0) / h) * h;
  }
  const std::size_t m = std::min<std::size_t>(200000, static_cast<std::size_t>(std::ceil((r_end + w.pulse_m + lr + o - g0) / h)) + 1);
  std::vector<std::complex<double>> field(m);
  const double k_wave = 2.0 * pi * w.ct->frequency_hz / w.c_true;
  const float* sig = w.sed->sigma.data();
  const double inv_inc = 1.0 / (FootprintTable::incidence_step_deg * deg);

  // The envelope each scatterer contributes is matched to L1's: L1's received intensity is the
  // seabed kernel convolved with P(x) = (rect[0, L] * centred rect of Lr) / Lr delayed by the
  // receiver's o (bottom_mean), so a scatterer's amplitude envelope is sqrt(P). Summed coherently,
  // E|sum a_i env(x - r_i)|^2 = sum |a_i|^2 P(x - r_i) is L1's intensity, and each sample is a
  // sum of complex phasors (not |field|^2 smoothed afterwards, which averaged the speckle down to
  // a 2.8-4.1 dB std).
  const double env_lo = o - 0.5 * lr, env_hi = o + w.pulse_m + 0.5 * lr;
  auto envelope = [&](double x) {
    if (lr <= 1e-9) return (x >= o && x < o + w.pulse_m) ? 1.0 : 0.0;
    const double ov = std::min(x - o + 0.5 * lr, w.pulse_m) - std::max(x - o - 0.5 * lr, 0.0);
    return ov > 0.0 ? std::sqrt(ov / lr) : 0.0;
  };
  const SeabedGrid grid = seabed_grid(in, g, footprint_d, r_end, std::max(100, config.coherent.scatterers_per_ping));
  const double* nrm = g.normal;
  const double* ax = g.axis;
  // Horizontal offset of the plane's foot from the transducer, and the radius (in the plane) of
  // the disc within r_end of the transducer; a point horizontally farther than that from the foot
  // is farther in the plane too.
  const double fn = p * nrm[0], fe = p * nrm[1];
  const double rho = std::sqrt(std::max(0.0, r_end * r_end - p * p));
  const double rho2 = rho * rho, r_end2 = r_end * r_end;
  const double cell = grid.cell_m;
  // Cells this ping can see: rows by north, then per row the east span of the disc, widened by
  // the sinusoidal grid's shear (east = e0 + de - t dn to first order) and a margin.
  const double t = grid.e0_m * grid.shear_per_m;
  const double reach = rho + std::hypot(fn, fe);
  const double margin = (1.0 + std::fabs(t)) * reach * reach * std::fabs(grid.shear_per_m) + 1e-3;
  const auto iy_lo = static_cast<long long>(std::floor((grid.n0_m + fn - rho) / cell));
  const auto iy_hi = static_cast<long long>(std::floor((grid.n0_m + fn + rho) / cell));
  for (long long iy = iy_lo; iy <= iy_hi; ++iy) {
    const double dn_a = static_cast<double>(iy) * cell - grid.n0_m, dn_b = dn_a + cell;
    const double dc = std::clamp(fn, dn_a, dn_b) - fn;
    const double half = std::sqrt(std::max(0.0, rho2 - dc * dc));
    const double lo = fe - half + std::min(-t * dn_a, -t * dn_b) - margin, hi = fe + half + std::max(-t * dn_a, -t * dn_b) + margin;
    const auto ix_lo = static_cast<long long>(std::floor((grid.e0_m + lo) / cell));
    const auto ix_hi = static_cast<long long>(std::floor((grid.e0_m + hi) / cell));
    for (long long ix = ix_lo; ix <= ix_hi; ++ix) {
      const std::uint64_t ch = seabed_cell_hash(seed_, grid.level, ix, iy);
      for (long j = 0; j < grid.per_cell; ++j) {
        const SeabedScatterer sc = seabed_scatterer(ch, j);
        const double n_s = (static_cast<double>(iy) + sc.u_north) * cell, e_s = (static_cast<double>(ix) + sc.u_east) * cell;
        const double dn = n_s - grid.n0_m;
        const double de = (e_s - grid.e0_m) + e_s * grid.shear_per_m * dn;
        const double hn = dn - fn, he = de - fe;
        if (hn * hn + he * he > rho2) continue;
        // On the ping's plane: normal . (dn, de, z) = P.
        const double z = (p - nrm[0] * dn - nrm[1] * de) / nrm[2];
        const double rr2 = dn * dn + de * de + z * z;
        if (rr2 > r_end2) continue;
        double r = std::sqrt(rr2);
        const double ci = std::min(1.0, p / r);
        const double cos_off = (dn * ax[0] + de * ax[1] + z * ax[2]) / r;
        const double b4 = w.ct->footprint->beam().two_way_from_cos(cos_off);
        const double x = std::acos(ci) * inv_inc;
        const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(x), FootprintTable::incidence_nodes - 2);
        const double f = std::min(1.0, x - static_cast<double>(i));
        const double sb = sig[i] + f * (sig[i + 1] - sig[i]);
        const double amp2 = sb * b4 * grid.area_per_scatterer_m2 * db_to_lin(-2.0 * w.alpha_db_per_m * r) / (rr2 * rr2);
        if (sigma_rel > 0.0) r = std::max(g0 + lr + h, r - std::clamp(seabed_relief(sc) * sigma_rel, -4.0 * sigma_rel, 4.0 * sigma_rel) * ci);
        const std::complex<double> a = std::sqrt(amp2) * std::polar(1.0, -2.0 * k_wave * (r - p));
        // The scatterer's complex envelope a * env(x - r) on the fine cells it reaches.
        const long first = std::max(0L, static_cast<long>(std::floor((r + env_lo - g0) / h)));
        const long last = std::min(static_cast<long>(m) - 1, static_cast<long>(std::ceil((r + env_hi - g0) / h)));
        for (long jj = first; jj <= last; ++jj) {
          const double e = envelope(g0 + (static_cast<double>(jj) + 0.5) * h - r);
          if (e > 0.0) field[static_cast<std::size_t>(jj)] += e * a;
        }
      }
    }
  }
  // The sampled intensity is |complex envelope|^2 (speckle develops in the complex sum, so its
  // intensity is exponential where many scatterers overlap: std 5.57 dB in dB, acoustics.md §1.11).
  std::vector<double> inten(m);
  for (std::size_t j = 0; j < m; ++j) inten[j] = std::norm(field[j]);
  // Each fine cell holds the intensity at its centre: one fine cell per sample (point samples), or
  // at most a quarter of a cell, averaged over it.
  for (std::size_t k = 0; k < w.n; ++k) {
    double a, b;
    w.cell_true(k, a, b);
    if (b <= g0) continue;
    const long ja = std::max(0L, static_cast<long>(std::floor((a - g0) / h)));
    const long jb = std::min(static_cast<long>(m) - 1, static_cast<long>(std::floor((b - g0) / h)));
    if (ja >= static_cast<long>(m)) break;
    double sum = 0.0, len = 0.0;
    for (long j = ja; j <= jb; ++j) {
      const double lo = std::max(a, g0 + static_cast<double>(j) * h), hi = std::min(b, g0 + static_cast<double>(j + 1) * h);
      if (hi <= lo) continue;
      sum += inten[static_cast<std::size_t>(j)] * (hi - lo);
      len += hi - lo;
    }
    if (len > 0.0) w.echo[k] += (sum / (b - a)) * w.tvg(k);
  }
}

}  // namespace

std::unique_ptr<PingStage> make_coherent_bottom_stage(const StageContext& ctx) {
  return std::make_unique<CoherentBottomStage>(ctx.seed);
}

}  // namespace echotwin::core::stages
