// Stage "second_trace" (L1-L3): what earlier transmissions send back into this ping's receive
// window (core/echo/second_trace.hpp, docs/model.md "Second-trace echoes"):
//
// - their bottom echo: its level at its true range, out to twice the seabed's distance, drawn
//   c_set S_n / 2 shallower under this ping's TVG, from the mean plane echo (bottom_kernel.cpp) at
//   every level;
// - their multiples and water column (layers, bubbles, fish, the charts' point targets): the
//   scene's own stages for those (assemble_earlier_echoes) run again on the window shifted by
//   c_set S_n / 2. A contribution drawn at device range r from true range r + d (d = c_set S_n / 2)
//   displays 20 log((r + d) / r) + 2 alpha d below what it shows at its own range; a span whose
//   smallest such deficit (at the window's far end) exceeds 60 dB is left out, and so are all older
//   ones (their deficit is larger still).
//
// The speckle stage that follows speckles them with the rest.

#include <algorithm>
#include <cmath>

#include "core/echo/second_trace.hpp"
#include "core/echo/stages/assembly.hpp"
#include "core/echo/stages/bottom_kernel.hpp"

namespace echotwin::core::stages {

namespace {

/// Deficits beyond this are not drawn (docs/model.md "Second-trace echoes": below the display's
/// colour range over any contribution's own level).
constexpr double max_deficit_db = 60.0;

class SecondTraceStage final : public PingStage {
 public:
  explicit SecondTraceStage(std::vector<AssembledStage> echoes) : echoes_(std::move(echoes)) {}

  void run(PingJob& j) const override {
    if (j.g.has_seabed) draw_bottom(j);
    if (!echoes_.empty()) draw_earlier_echoes(j);
  }

 private:
  static void draw_bottom(PingJob& j) {
    const Geometry& g = j.g;
    Work& w = j.w;
    const double end_true_m = 2.0 * g.perpendicular_m / std::cos(std::min(g.tilt_rad, 1.4));
    for (const double span_s : second_trace_spans_s(j.ch, j.in.ping_number, g.perpendicular_m, end_true_m, w.c_true)) {
      Work wt = w;
      wt.start_dev_m += w.c_set * span_s / 2.0;
      wt.echo.assign(w.n, 0.0);
      add_plane_echo(j.config, g, wt, g.perpendicular_m, 1.0);
      for (std::size_t k = 0; k < w.n; ++k) w.echo[k] += wt.echo[k];
    }
  }

  /// The true range (m) past which none of the earlier echoes lies: the multiples' last order's
  /// tail (as the bottom's, twice its plane's distance) over a seabed, else the water column's
  /// deepest configured feature.
  static double earlier_echoes_end_m(const PingJob& j) {
    const EchoConfig& c = j.config;
    const double zt = std::max(0.0, j.zt);
    if (j.g.has_seabed) {
      const double tail = 2.0 * j.g.perpendicular_m / std::cos(std::min(j.g.tilt_rad, 1.4));
      const int orders = std::max(1, c.multiples.count);
      return orders * tail + (orders - 1) * zt;
    }
    double z = 0.0;
    for (const auto& l : c.phenomena.layers) z = std::max(z, l.depth_m + 0.5 * l.thickness_m + std::fabs(l.wave_amplitude_m));
    if (c.phenomena.fish) {
      z = std::max(z, c.phenomena.fish->max_depth_m);
      for (const auto& s : c.phenomena.fish->schools) z = std::max(z, s.depth_m + 0.5 * s.height_m);
    }
    // The bubble band: where its Sv has fallen max_deficit_db under the surface's.
    if (c.phenomena.bubbles) z = std::max(z, max_deficit_db / db_per_neper_intensity * std::max(0.1, c.phenomena.bubbles->e_folding_depth_m));
    return std::max(0.0, z - zt) / j.cos_v;
  }

  void draw_earlier_echoes(PingJob& j) const {
    Work& w = j.w;
    if (w.n == 0) return;
    const double window_end_dev = w.start_dev_m + static_cast<double>(w.n) * w.step_dev_m;
    const double end_true_m = earlier_echoes_end_m(j);
    for (const double span_s : second_trace_spans_s(j.ch, j.in.ping_number, 0.0, end_true_m, w.c_true)) {
      const double d_dev = w.c_set * span_s / 2.0;
      const double least_deficit_db = 20.0 * std::log10((window_end_dev + d_dev) / std::max(0.5, window_end_dev)) +
                                      2.0 * w.alpha_db_per_m * d_dev * w.true_per_dev;
      if (least_deficit_db > max_deficit_db) break;
      PingJob e = j;  // the same ping, ship and generator; its own buffers
      e.coherent_part.clear();
      e.unspeckled.clear();
      e.w.start_dev_m += d_dev;
      e.w.echo.assign(w.n, 0.0);
      // tvg_tab stays this ping's (the TVG of the range each sample is drawn at); what the stages
      // give as the level shown under the full law at their own range (layers, bubbles) is scaled
      // by the share of that law the TVG at the drawn range applies: law(r) / law(r + d).
      const double absorb = db_to_lin(-2.0 * w.alpha_db_per_m * d_dev * w.true_per_dev);
      for (std::size_t k = 0; k < w.n; ++k) {
        const double r = std::max(0.5, w.start_dev_m + static_cast<double>(k) * w.step_dev_m);
        const double q = r / (r + d_dev);
        e.w.tvg_share[k] *= q * q * absorb;
      }
      for (const auto& s : echoes_) s.stage->run(e);
      // Past end_true_m the plane kernels (the multiples) lie more than 50 dB under their peak
      // (twice the plane's distance, as for the bottom's second trace), and Delta adds at least
      // 6 dB more (d is at least the window's length): at the 60 dB cut, so the far tails the
      // kernel computes out to the window's end are not drawn.
      for (std::size_t k = 0; k < w.n; ++k) {
        double a, b;
        e.w.cell_true(k, a, b);
        if (a - w.pulse_m > end_true_m) break;
        w.echo[k] += e.w.echo[k];
      }
    }
  }

  std::vector<AssembledStage> echoes_;  ///< the scene's multiples and water-column stages
};

}  // namespace

std::unique_ptr<PingStage> make_second_trace_stage(const StageContext& ctx) {
  return std::make_unique<SecondTraceStage>(assemble_earlier_echoes(ctx));
}

}  // namespace echotwin::core::stages
