// Stability sweeps of the Jackson model (issue 4): every catalogue sediment x 1 kHz-1 MHz (log steps)
// x grazing angles including 0, 1e-9, 89.999999 and 90 deg, and each parameter at the ends of its range.
// The result must be finite or an explicit no return, bounded by [no_return_sb_db, max_sb_db], and
// without jumps: |dS_b| <= 0.5 dB per 0.01 deg from 0.5 to 89.5 deg, and <= 0.5 dB per 2 % of theta
// below 0.5 deg and per 2 % of (90 deg - theta) above 89.5 deg. Near both ends S_b follows power laws
// (~theta^5 at grazing incidence, the Kirchhoff lobe's (90 - theta)^(-2 (1 + alpha)) at normal incidence):
// a fixed 0.01 deg step there measures the power law, not a discontinuity. The one documented steep
// place (the critical angle of a nearly lossless bed) is excluded; docs/model.md explains it.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "core/seabed/jackson.hpp"

using namespace echotwin::core;

namespace {

std::vector<double> log_frequencies_hz() {
  std::vector<double> f;
  for (int i = 0; i <= 12; ++i) f.push_back(1000.0 * std::pow(10.0, i * 0.25));  // 1 kHz ... 1 MHz
  return f;
}

struct SweepStats {
  double max_jump_db = 0.0;
  double max_jump_at_deg = 0.0;
  double max_sb_db = -1e9;
};

// Checks one (params, frequency): bounds at special angles and the jump criteria. Returns the worst jump
// outside the exclusions passed in (angles within +-exclude_halfwidth_deg of each exclude_centre_deg).
SweepStats sweep(const JacksonModel& m, const std::string& what, const std::vector<std::pair<double, double>>& exclude = {}) {
  SweepStats st;
  auto check_value = [&](double g, const BackscatterTerms& t) {
    ASSERT_TRUE(std::isfinite(t.sb_db)) << what << " at " << g;
    ASSERT_TRUE(std::isfinite(t.interface_db) && std::isfinite(t.volume_db)) << what << " at " << g;
    ASSERT_GE(t.sb_db, no_return_sb_db) << what << " at " << g;
    ASSERT_LE(t.sb_db, max_sb_db + 1e-9) << what << " at " << g;
    if (!t.has_return) {
      ASSERT_EQ(t.sb_db, no_return_sb_db) << what << " at " << g;
    }
    for (double v : {t.sigma_kr, t.sigma_cr, t.sigma_v, t.sigma_lr, t.f_x, t.f_y, t.shadow})
      ASSERT_TRUE(std::isfinite(v) && v >= 0.0) << what << " at " << g;
    st.max_sb_db = std::max(st.max_sb_db, t.sb_db);
  };
  for (double g : {0.0, 1e-300, 1e-9, 1e-6, 0.001, 89.999999, 90.0 - 1e-12, 90.0, 90.0 + 1e-12}) {
    const auto t = m.terms(g);
    check_value(g, t);
    if (g == 0.0) {
      EXPECT_FALSE(t.has_return) << what;
    }
  }
  auto excluded = [&](double g) {
    for (const auto& [c, hw] : exclude)
      if (std::abs(g - c) <= hw) return true;
    return false;
  };
  auto step = [&](double g, double& prev) {
    const auto t = m.terms(g);
    check_value(g, t);
    const double jump = std::abs(t.sb_db - prev);
    if (!excluded(g) && jump > st.max_jump_db) st.max_jump_db = jump, st.max_jump_at_deg = g;
    prev = t.sb_db;
  };
  // Relative steps below 0.5 deg.
  double prev = m.sb_db(0.001);
  for (double g = 0.001 * 1.02; g < 0.5; g *= 1.02) step(g, prev);
  // 0.01 deg steps from 0.5 to 89.5 deg.
  prev = m.sb_db(0.5);
  for (int i = 51; i <= 8950; ++i) step(i * 0.01, prev);
  // Relative steps in (90 - theta) above 89.5 deg, down to 1e-7 deg from normal, then 90 itself.
  for (double psi = 0.5 / 1.02; psi > 1e-7; psi /= 1.02) step(90.0 - psi, prev);
  step(90.0, prev);
  return st;
}

}  // namespace

TEST(JacksonStability, EveryCatalogueSedimentFrom1kHzTo1MHz) {
  double worst = 0.0, top = -1e9;
  std::string worst_where, top_where;
  for (const Sediment& s : sediment_catalogue()) {
    for (const double f : log_frequencies_hz()) {
      auto m = JacksonModel::create(s.params, f);
      ASSERT_TRUE(m.ok());
      const std::string what = s.name + " @ " + std::to_string(static_cast<long>(f)) + " Hz";
      const SweepStats st = sweep(*m, what);
      EXPECT_LE(st.max_jump_db, 0.5) << what << " at " << st.max_jump_at_deg << " deg";
      if (st.max_jump_db > worst) worst = st.max_jump_db, worst_where = what + " " + std::to_string(st.max_jump_at_deg);
      if (st.max_sb_db > top) top = st.max_sb_db, top_where = what;
    }
  }
  std::printf("[ sweep ] catalogue: worst jump %.3f dB (%s), highest S_b %.2f dB (%s)\n", worst, worst_where.c_str(),
              top, top_where.c_str());
}

TEST(JacksonStability, ParametersAtTheEndsOfTheirRanges) {
  const SedimentParams base = find_sediment("fine-sand")->params;
  struct Case {
    std::string name;
    SedimentParams p;
    bool jump_checked = true;  // false: a documented steep place covers the whole sweep (see below)
  };
  std::vector<Case> cases;
  auto with = [&](std::string n, auto set) {
    SedimentParams p = base;
    set(p);
    cases.push_back({std::move(n), p});
  };
  with("gamma=2+1e-9", [](SedimentParams& p) { p.spectral_exponent = 2.0 + 1e-9; });
  with("gamma=2.001", [](SedimentParams& p) { p.spectral_exponent = 2.001; });
  with("gamma=4-1e-9", [](SedimentParams& p) { p.spectral_exponent = 4.0 - 1e-9; });
  with("gamma=3.999", [](SedimentParams& p) { p.spectral_exponent = 3.999; });
  with("delta=0", [](SedimentParams& p) { p.loss_parameter = 0.0; });
  with("delta=1e-12", [](SedimentParams& p) { p.loss_parameter = 1e-12; });
  with("delta=1", [](SedimentParams& p) { p.loss_parameter = 1.0; });
  with("nu=1.001", [](SedimentParams& p) { p.sound_speed_ratio = 1.001; });
  with("nu=0.9", [](SedimentParams& p) { p.sound_speed_ratio = 0.9; });
  with("nu=1 delta=0", [](SedimentParams& p) { p.sound_speed_ratio = 1.0, p.loss_parameter = 0.0; });
  with("nu=0.5", [](SedimentParams& p) { p.sound_speed_ratio = 0.5; });
  with("nu=5", [](SedimentParams& p) { p.sound_speed_ratio = 5.0; });
  with("w2=1e-12", [](SedimentParams& p) { p.spectral_strength_cm4 = 1e-12; });
  with("w2=1e-300", [](SedimentParams& p) { p.spectral_strength_cm4 = 1e-300; });
  with("w2=10", [](SedimentParams& p) { p.spectral_strength_cm4 = 10.0; });
  with("rho=0.01", [](SedimentParams& p) { p.density_ratio = 0.01; });
  with("rho=10", [](SedimentParams& p) { p.density_ratio = 10.0; });
  with("rho=1 nu=1 delta=0", [](SedimentParams& p) { p.density_ratio = 1.0, p.sound_speed_ratio = 1.0, p.loss_parameter = 0.0; });
  with("sigma2=0", [](SedimentParams& p) { p.volume_parameter = 0.0; });
  with("sigma2=0.1", [](SedimentParams& p) { p.volume_parameter = 0.1; });
  for (const Case& c : cases) {
    ASSERT_FALSE(check_params(c.p)) << c.name;
    double case_jump = 0.0, case_excluded_jump = 0.0, case_top = -1e9;
    for (const double f : log_frequencies_hz()) {
      auto m = JacksonModel::create(c.p, f);
      ASSERT_TRUE(m.ok()) << c.name;
      const std::string what = c.name + " @ " + std::to_string(static_cast<long>(f)) + " Hz";
      const auto& k = m->constants();
      // The documented steep place (docs/model.md "Where S_b is steep"): the critical angle of a nearly
      // lossless bed (delta < 1e-3). The volume term switches on at theta_c within a fraction of a degree
      // (a step in the delta -> 0 limit, smeared only by the slope average): excluded within
      // 1.5 atan(s) + 0.5 deg of theta_c.
      std::vector<std::pair<double, double>> exclude;
      if (c.p.loss_parameter < 1e-3 && c.p.sound_speed_ratio > 1.0) {
        const double thc = std::acos(1.0 / c.p.sound_speed_ratio) * 180.0 / std::numbers::pi;
        exclude.push_back({thc, 1.5 * std::atan(k.s) * 180.0 / std::numbers::pi + 0.5});
      }
      const SweepStats st = sweep(*m, what, exclude);
      case_jump = std::max(case_jump, st.max_jump_db);
      case_top = std::max(case_top, st.max_sb_db);
      if (!exclude.empty()) case_excluded_jump = std::max(case_excluded_jump, sweep(*m, what).max_jump_db);
      if (c.jump_checked) {
        EXPECT_LE(st.max_jump_db, 0.5) << what << " at " << st.max_jump_at_deg << " deg";
      }
    }
    std::printf("[ sweep ] %-20s worst jump %.3f dB, inside the exclusion %.3f dB, highest S_b %.2f dB\n", c.name.c_str(),
                case_jump, case_excluded_jump, case_top);
  }
}
