// Stage "fish" (L2, L3): single fish and schools, both fixed in the world (acoustics.md §1.13,
// docs/model.md "Fish in the world"), so a ship that passes over a fish sees its range fall and
// rise again (the arch an echo sounder draws) and a stationary ship sees the same fish ping after
// ping. Single fish live in the cells of an earth-fixed horizontal grid (world_fish), drawn from
// the engine's seed like L2's speckle; a school's fish are drawn once, when the stage is built.

#include <algorithm>
#include <limits>

#include "core/echo/stages/ping_job.hpp"

namespace echotwin::core::stages {

namespace {

// The single fish of the world near a transducer: the cells (fish_cell_m square) of the earth-fixed
// sinusoidal grid within reach_m of it (as L3's seabed grid: north = R lat, east = R lon cos lat,
// equal-area), each holding a Poisson number of fish of mean density * cell area * (max - min
// depth), each at a hashed place, depth and length (normal, length_cm +- length_std_cm, at least
// 1 cm), all a pure function of the engine's seed and the cell. visit(north_m, east_m, depth_m,
// length_cm) gets each fish's offset from the transducer.
template <class Visit>
void world_fish(std::uint64_t seed, const PingInput& in, const FishConfig& fc, double reach_m, Visit&& visit) {
  constexpr double earth_r = 6371000.0, fish_cell_m = 10.0;
  const double lat = std::clamp(finite_or(in.transducer.lat_deg, 0.0), -89.0, 89.0) * deg;
  const double lon = std::remainder(finite_or(in.transducer.lon_deg, 0.0), 360.0) * deg;
  const double n0 = earth_r * lat, e0 = earth_r * lon * std::cos(lat), shear = std::tan(lat) / earth_r;
  const double span = std::max(0.0, fc.max_depth_m - fc.min_depth_m);
  // At most 4096 fish per 10 m cell (density 10 m^-3 over 60 m would be 60 000): beyond that a
  // beam holds so many that they are a layer, which the scene should say as a layer.
  const double mean = std::min(4096.0, fc.density_per_m3 * fish_cell_m * fish_cell_m * span);
  const double reach = std::min(reach_m, 2000.0) + fish_cell_m;
  const auto iy_lo = static_cast<long long>(std::floor((n0 - reach) / fish_cell_m));
  const auto iy_hi = static_cast<long long>(std::floor((n0 + reach) / fish_cell_m));
  const auto ix_lo = static_cast<long long>(std::floor((e0 - reach * (1.0 + std::fabs(e0 * shear))) / fish_cell_m));
  const auto ix_hi = static_cast<long long>(std::floor((e0 + reach * (1.0 + std::fabs(e0 * shear))) / fish_cell_m));
  for (long long iy = iy_lo; iy <= iy_hi; ++iy) {
    for (long long ix = ix_lo; ix <= ix_hi; ++ix) {
      const std::uint64_t h = world_cell_hash(seed, 0xf15bf15bULL, ix, iy);
      // Poisson count by the inverse CDF of one uniform (mean <= 4096: the loop ends near it).
      const double u = open_unit_of(h);
      int count = 0;
      double term = std::exp(-mean), cdf = term;
      if (mean > 700.0) {
        // exp(-mean) underflows: the normal approximation of the Poisson law.
        const double g = normal_of(h, splitmix64(h));
        count = static_cast<int>(std::max(0.0, std::round(mean + std::sqrt(mean) * g)));
      } else {
        while (u > cdf && count < 8192) {
          ++count;
          term *= mean / count;
          cdf += term;
        }
      }
      for (int j = 0; j < count; ++j) {
        const std::uint64_t f1 = splitmix64(h + static_cast<std::uint64_t>(j + 1) * 0x9e3779b97f4a7c15ULL);
        const std::uint64_t f2 = splitmix64(f1), f3 = splitmix64(f2), f4 = splitmix64(f3), f5 = splitmix64(f4);
        const double n_s = (static_cast<double>(iy) + unit_of(f1)) * fish_cell_m;
        const double e_s = (static_cast<double>(ix) + unit_of(f2)) * fish_cell_m;
        const double dn = n_s - n0;
        const double de = (e_s - e0) + e_s * shear * dn;
        if (dn * dn + de * de > reach * reach) continue;
        const double depth = fc.min_depth_m + span * unit_of(f3);
        const double z = normal_of(f4, f5);
        visit(dn, de, depth, std::max(1.0, fc.length_cm + fc.length_std_cm * z));
      }
    }
  }
}

struct SchoolFish {
  double north_m, east_m, depth_m, sigma_bs;
};

class FishStage final : public PingStage {
 public:
  FishStage(const FishConfig& fc, std::uint64_t seed) : seed_(seed) {
    // Schools: fish positions fixed in the world, drawn once from a seed of the school's index.
    for (std::size_t s = 0; s < fc.schools.size(); ++s) {
      const auto& sc = fc.schools[s];
      std::mt19937_64 g(0x5eedULL + s);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      std::vector<SchoolFish> fish;
      const int count = std::clamp(sc.count, 0, 200000);
      while (static_cast<int>(fish.size()) < count) {
        const double x = u(g), y = u(g), z = u(g);
        if (x * x + y * y + z * z > 1.0) continue;
        fish.push_back({x * sc.radius_m, y * sc.radius_m, sc.depth_m + 0.5 * z * sc.height_m, db_to_lin(sc.ts_db)});
      }
      schools_.push_back(std::move(fish));
    }
  }

  void run(PingJob& j) const override {
    const EchoConfig& config = j.config;
    const PingInput& in = j.in;
    const ChannelSettings& ch = j.ch;
    const Geometry& g = j.g;
    Work& w = j.w;
    const ChannelTables* ct = w.ct;
    const std::size_t n = w.n;
    const double zt = j.zt;
    const Ping& out = j.out;
    const auto& fc = *config.phenomena.fish;
    const double cone = std::min(80.0, ch.beam_width_deg) * deg;  // b^4 is ~ -24 dB at a full width off axis
    const double cos_cone = std::cos(cone);
    double r_max = (w.start_dev_m + n * w.step_dev_m) * w.true_per_dev;
    if (out.true_depth_below_transducer_m) r_max = std::min(r_max, *out.true_depth_below_transducer_m);
    const double seabed_z = g.has_seabed ? *in.seabed_depth_below_surface_m : std::numeric_limits<double>::infinity();
    if (fc.density_per_m3 > 0.0 && fc.max_depth_m > std::max(fc.min_depth_m, zt)) {
      const double z_hi = std::min(fc.max_depth_m, seabed_z);
      const double reach = std::max(0.0, z_hi - zt) * std::tan(std::min(80.0 * deg, 2.0 * cone));
      world_fish(seed_, in, fc, reach, [&](double dn, double de, double depth_m, double length_cm) {
        if (depth_m >= seabed_z || depth_m <= zt) return;
        const double v[3] = {dn, de, depth_m - zt};
        const double r = std::sqrt(dot(v, v));
        if (!(r > 0.1) || r > r_max) return;
        const double c = dot(v, g.axis) / r;
        if (c < cos_cone) return;
        const double ts = 20.0 * std::log10(length_cm) - 67.4;  // Foote (1987), physoclists at 38 kHz
        w.add_point_echo(r, db_to_lin(ts) * ct->footprint->beam().two_way_from_cos(c));
      });
    }
    if (!schools_.empty()) {
      const double lat = in.transducer.lat_deg * deg;
      const double m_lat = 111132.954 - 559.822 * std::cos(2 * lat), m_lon = 111412.84 * std::cos(lat);
      for (std::size_t s = 0; s < schools_.size(); ++s) {
        const auto& sc = fc.schools[s];
        const double dn = (sc.centre.lat_deg - in.transducer.lat_deg) * m_lat;
        const double de = (sc.centre.lon_deg - in.transducer.lon_deg) * m_lon;
        const double reach = std::fabs(sc.depth_m) * std::tan(std::min(80.0 * deg, 2.0 * cone)) + sc.radius_m;
        if (std::hypot(dn, de) > reach) continue;
        for (const auto& f : schools_[s]) {
          const double v[3] = {dn + f.north_m, de + f.east_m, f.depth_m - zt};
          const double r = std::sqrt(dot(v, v));
          if (!(r > 0.1)) continue;
          w.add_point_echo(r, f.sigma_bs * ct->footprint->beam().two_way_from_cos(dot(v, g.axis) / r));
        }
      }
    }
  }

 private:
  std::uint64_t seed_;                              ///< the world's seed: the single fish
  std::vector<std::vector<SchoolFish>> schools_;    ///< per school, its fish about its centre
};

}  // namespace

std::unique_ptr<PingStage> make_fish_stage(const StageContext& ctx) {
  return std::make_unique<FishStage>(*ctx.config.phenomena.fish, ctx.seed);
}

}  // namespace echotwin::core::stages
