// Stage "bubbles" (L2, L3): the wind's near-surface bubble band (acoustics.md §1.14; its profile
// in bubble_band.hpp), drawn as its Sv. The hull's aeration drop-outs are the aeration stage's.

#include "core/echo/stages/bubble_band.hpp"

namespace echotwin::core::stages {

namespace {

class BubblesStage final : public PingStage {
 public:
  void run(PingJob& j) const override {
    const BubbleBand band = bubble_band(j.config);
    Work& w = j.w;
    for (std::size_t k = 0; k < w.n; ++k) {
      double a, b;
      const double r = w.cell_true(k, a, b);
      const double z = j.zt + r * j.cos_v;
      const double sv_db = band.sv_db(z);
      if (sv_db < -150.0) break;
      w.echo[k] += db_to_lin(sv_db) * w.tvg_share[k];
    }
  }
};

}  // namespace

std::unique_ptr<PingStage> make_bubbles_stage(const StageContext&) { return std::make_unique<BubblesStage>(); }

}  // namespace echotwin::core::stages
