// Jackson / APL-UW model: golden intermediate values (jackson-model.md §7), catalogue contents,
// parameter checks, Jackson's published APL-UW 2000 results where the models should agree (§8),
// and the display alpha (seed Table 4).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "core/seabed/display_alpha.hpp"
#include "core/seabed/jackson.hpp"
#include "core/seabed/sediment.hpp"

using namespace echotwin::core;

namespace {

// Seed Table 3 fine sand, 38 kHz, c = 1500 m/s: the §7 case.
SedimentParams golden_fine_sand() { return SedimentParams{1.615902, 1.139692, 0.01610051, 0.002, 3.25, 0.0035}; }

JacksonModel golden_model() {
  auto m = JacksonModel::create(golden_fine_sand(), 38000.0, 1500.0);
  EXPECT_TRUE(m.ok());
  return *m;
}

// The golden values are printed with 6-7 significant digits: compare to 1e-6 relative or half a unit
// of the last printed digit, whichever is larger (a tighter test would test the rounding of §7).
void expect_printed(double actual, double printed, double last_digit_unit, const char* what) {
  const double tol = std::max(1e-6 * std::abs(printed), 0.5 * last_digit_unit);
  EXPECT_NEAR(actual, printed, tol) << what;
}

}  // namespace

TEST(JacksonGolden, ConstantsForSeedFineSandAt38kHz) {
  const JacksonModel m = golden_model();
  const auto& c = m.constants();
  expect_printed(c.k_per_cm, 1.591740, 1e-6, "k (cm^-1)");
  EXPECT_DOUBLE_EQ(c.alpha, 0.625);
  expect_printed(c.a, 1.689248, 1e-6, "a");
  expect_printed(c.b, 1.413167, 1e-6, "b");
  expect_printed(c.ch2, 0.0391131, 1e-7, "C_h^2");
  expect_printed(c.qc, 0.0466089, 1e-7, "q_c");
  expect_printed(c.s2, 0.00687470, 1e-8, "s^2");
  expect_printed(c.s, 0.0829138, 1e-7, "s");
  expect_printed(c.theta_s_deg, 4.7398, 1e-4, "theta_s");
  expect_printed(c.c4, 0.114092, 1e-6, "C4");
  expect_printed(c.cos_theta_kdb, 0.529049, 1e-6, "cos theta_kdB");
  expect_printed(c.theta_kdb_deg, 58.059, 1e-3, "theta_kdB");
  expect_printed(c.r90.real(), 0.296137, 1e-6, "Re R90");
  expect_printed(c.r90.imag(), -0.007344, 1e-6, "Im R90");
  expect_printed(std::abs(c.r90), 0.296228, 1e-6, "|R90|");
  expect_printed(c.theta_c_deg, 28.666, 1e-3, "theta_c");
  expect_printed(c.f_y, 0.98923, 1e-5, "f(y)");
}

TEST(JacksonGolden, TermsAtSelectedAngles) {
  const JacksonModel m = golden_model();
  struct Row {
    double theta, kr, cr, v, core_db, full_db;
  };
  const Row rows[] = {
      {10.0, 2.4170e-4, 1.46675e-4, 8.12169e-5, -36.423, -36.448},
      {30.0, 3.66873e-4, 1.01813e-3, 2.19932e-3, -24.925, -24.936},
      {60.0, 2.15510e-3, 2.18305e-3, 4.14221e-3, -22.007, -22.009},
      {85.0, 0.183538, 0.677140, 4.67177e-3, -7.254, -7.261},
  };
  for (const Row& r : rows) {
    SCOPED_TRACE(r.theta);
    const BackscatterTerms t = m.terms(r.theta);
    ASSERT_TRUE(t.has_return);
    // Six printed digits: the unit of the last digit is 10^(floor(log10|v|) - 5) (5 for 2.4170e-4).
    auto unit = [](double v, int digits) { return std::pow(10.0, std::floor(std::log10(std::abs(v))) - (digits - 1)); };
    expect_printed(t.sigma_kr, r.kr, unit(r.kr, r.theta == 10.0 ? 5 : 6), "sigma_kr");
    expect_printed(t.sigma_cr, r.cr, unit(r.cr, 6), "sigma_cr");
    expect_printed(t.sigma_v, r.v, unit(r.v, 6), "sigma_v");
    expect_printed(t.core_sb_db, r.core_db, 1e-3, "S_b core");
    expect_printed(t.sb_db, r.full_db, 1e-3, "S_b full");
    // The weights must combine as documented.
    EXPECT_NEAR(t.sigma_mr, t.f_x * t.sigma_kr + (1 - t.f_x) * t.sigma_cr, 1e-15);
    EXPECT_NEAR(std::pow(10.0, t.sb_db / 10.0), t.sigma_interface + t.sigma_volume, 1e-12 * std::pow(10.0, t.sb_db / 10.0));
  }
  // P and R at 10 and 30 degrees.
  const auto t10 = m.terms(10.0);
  expect_printed(t10.p.real(), 0.027653, 1e-6, "Re P(10)");
  expect_printed(t10.p.imag(), 0.448249, 1e-6, "Im P(10)");
  expect_printed(t10.r.real(), -0.415469, 1e-6, "Re R(10)");
  expect_printed(t10.r.imag(), -0.850006, 1e-6, "Im R(10)");
  const auto t30 = m.terms(30.0);
  expect_printed(t30.p.real(), 0.160217, 1e-6, "Re P(30)");
  expect_printed(t30.p.imag(), 0.077367, 1e-6, "Im P(30)");
  expect_printed(t30.r.real(), 0.658440, 1e-6, "Re R(30)");
  expect_printed(t30.r.imag(), -0.132527, 1e-6, "Im R(30)");
  expect_printed(m.terms(60.0).f_x, 0.910841, 1e-6, "f(x) at 60");
  EXPECT_LT(t10.f_x, 1e-15);
  EXPECT_NEAR(m.terms(85.0).f_x, 1.0, 5e-7);
}

TEST(JacksonGolden, UnitsAreCentimetresWhateverTheCaller) {
  // The same bed at twice the sound speed and twice the frequency has the same k: identical result.
  auto a = JacksonModel::create(golden_fine_sand(), 38000.0, 1500.0);
  auto b = JacksonModel::create(golden_fine_sand(), 50666.666666666667, 2000.0);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(a->sb_db(30.0), b->sb_db(30.0), 1e-9);
  // Using k in m^-1 with w2 in cm^4 would raise sigma_pr by 10 log10(100^(4-gamma)) = +15 dB: the
  // perturbation term scales as k^(4-gamma) at fixed angle, so doubling f raises it by 10 log10(2^0.75).
  auto c = JacksonModel::create(golden_fine_sand(), 76000.0, 1500.0);
  EXPECT_NEAR(10 * std::log10(c->terms(30.0).sigma_pr / a->terms(30.0).sigma_pr), 10 * std::log10(std::pow(2.0, 0.75)), 1e-9);
}

TEST(JacksonGolden, KirchhoffAtNormalIncidenceMatchesTheExactIntegralLimit) {
  // sigma_kr(90) = |R90|^2 Gamma(1/alpha) q_c^(-1/alpha) / (16 pi alpha) (jackson-model.md §3.4).
  const JacksonModel m = golden_model();
  const auto& c = m.constants();
  const double expected = std::norm(c.r90) * std::tgamma(1.0 / c.alpha) * std::pow(c.qc, -1.0 / c.alpha) /
                          (16.0 * std::numbers::pi * c.alpha);
  EXPECT_NEAR(m.terms(90.0).sigma_kr, expected, 1e-9 * expected);
}

TEST(SedimentCatalogue, RegressionsReproduceTr9407Table2) {
  // TR 9407 Table 2 transcription (org-arl/UnderwaterAcoustics.jl) at M_z -1, 0.5, 1.5, 2.5, 6, 9.
  struct Row {
    double mz, rho, nu, delta;
  };
  const Row rows[] = {{-1.0, 2.492, 1.3370, 0.01705}, {0.5, 2.231, 1.2503, 0.01638}, {1.5, 1.845, 1.1782, 0.01624},
                      {2.5, 1.451, 1.1073, 0.01602},  {6.0, 1.149, 0.9873, 0.00386}, {9.0, 1.145, 0.9800, 0.00148}};
  for (const Row& r : rows) {
    SCOPED_TRACE(r.mz);
    const SedimentParams p = params_from_grain_size_phi(r.mz);
    EXPECT_NEAR(p.density_ratio, r.rho, 5e-4);
    EXPECT_NEAR(p.sound_speed_ratio, r.nu, 5e-5);
    EXPECT_NEAR(p.loss_parameter, r.delta, 5e-6);
  }
}

TEST(SedimentCatalogue, SeedClassesAndAliases) {
  for (const char* n : {"rock", "sand-gravel", "very-coarse-sand", "coarse-sand", "medium-sand", "fine-sand", "silt", "clay"})
    EXPECT_NE(find_sediment(n), nullptr) << n;
  // Seed names and spellings.
  EXPECT_EQ(find_sediment("open sand"), find_sediment("coarse-sand"));
  EXPECT_EQ(find_sediment("Mucky"), find_sediment("silt"));
  EXPECT_EQ(find_sediment("gravel"), find_sediment("sand-gravel"));
  EXPECT_EQ(find_sediment("sand\xE2\x80\x93gravel"), find_sediment("sand-gravel"));  // en dash as the seed writes it
  EXPECT_EQ(find_sediment("very_coarse_sand"), find_sediment("very-coarse-sand"));
  EXPECT_EQ(find_sediment("mud-of-the-moon"), nullptr);
  // The names the synthetic chart uses stay valid.
  for (const char* n : {"rock", "medium-sand", "silt", "clay"}) EXPECT_NE(find_sediment(n), nullptr) << n;

  // Seed fine sand and silt/clay rows agree with the regressions (jackson-model.md §4.1)...
  const Sediment* fine = find_sediment("fine-sand");
  const Sediment* seed_fine = find_sediment("seed-fine-sand");
  ASSERT_TRUE(fine && seed_fine);
  EXPECT_NEAR(fine->params.density_ratio, seed_fine->params.density_ratio, 5e-4);
  EXPECT_NEAR(fine->params.sound_speed_ratio, seed_fine->params.sound_speed_ratio, 1e-4);
  EXPECT_NEAR(fine->params.loss_parameter, seed_fine->params.loss_parameter, 2.5e-5);
  // ... while the printed coarse sands carry the 1.2278 typo; the catalogue has the regression value.
  EXPECT_NEAR(find_sediment("coarse-sand")->params.sound_speed_ratio, 1.2778, 1e-9);
  EXPECT_NEAR(find_sediment("seed-open-sand")->params.sound_speed_ratio, 1.2278, 1e-12);
  EXPECT_NEAR(find_sediment("very-coarse-sand")->params.sound_speed_ratio, 1.336961, 1e-6);
  EXPECT_NEAR(find_sediment("medium-sand")->params.sound_speed_ratio, 1.224126, 1e-6);
  EXPECT_NEAR(find_sediment("silt")->params.spectral_strength_cm4, 5.175e-4, 1e-12);

  // Canonical names are unique and every catalogue entry passes its own range check.
  std::set<std::string> names;
  for (const auto& s : sediment_catalogue()) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_FALSE(check_params(s.params)) << s.name;
  }
  EXPECT_EQ(seed_sediments().size(), 8u);
  EXPECT_EQ(seed_sediments().front().name, "rock");
  EXPECT_EQ(seed_sediments().back().name, "clay");
}

TEST(SedimentParamsCheck, RejectsOutOfRangeWithNameAndRange) {
  SedimentParams p = golden_fine_sand();
  p.spectral_exponent = 4.0;
  auto e = check_params(p);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->parameter, "gamma");
  EXPECT_NE(e->message().find("2 < gamma < 4"), std::string::npos);
  p.spectral_exponent = 2.0;
  EXPECT_TRUE(check_params(p));
  p.spectral_exponent = std::nan("");
  EXPECT_TRUE(check_params(p));
  p = golden_fine_sand();
  p.spectral_strength_cm4 = 0.0;
  EXPECT_EQ(check_params(p)->parameter, "w2_cm4");
  p = golden_fine_sand();
  p.loss_parameter = -1e-9;
  EXPECT_EQ(check_params(p)->parameter, "delta");
  EXPECT_TRUE(check_frequency_hz(-38000.0));
  EXPECT_TRUE(check_frequency_hz(std::nan("")));
  EXPECT_FALSE(check_frequency_hz(38000.0));
  EXPECT_TRUE(check_sound_speed_mps(0.0));
  auto m = JacksonModel::create(golden_fine_sand(), -1.0);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().parameter, "frequency_hz");
  EXPECT_EQ(jackson_sb_db(golden_fine_sand(), -1.0, 30.0), no_return_sb_db);
}

TEST(JacksonModelAngles, NoReturnAndMirroring) {
  const JacksonModel m = golden_model();
  for (double g : {0.0, -1.0, 180.0, 400.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    const auto t = m.terms(g);
    EXPECT_FALSE(t.has_return) << g;
    EXPECT_EQ(t.sb_db, no_return_sb_db) << g;
  }
  EXPECT_DOUBLE_EQ(m.sb_db(120.0), m.sb_db(60.0));
  EXPECT_NEAR(m.sb_db(90.0 + 1e-12), m.sb_db(90.0), 1e-9);
  // The per-call exact form is the same model.
  EXPECT_DOUBLE_EQ(jackson_sb_db(golden_fine_sand(), 38000.0, 30.0), m.sb_db(30.0));
}

// ---- Jackson's published APL-UW 2000 results (jackson-published-apl2000.csv, §8) ----

namespace {

std::map<std::pair<std::string, int>, std::map<int, double>> read_published() {
  std::map<std::pair<std::string, int>, std::map<int, double>> out;
  std::ifstream in(std::string(ECHOTWIN_TEST_DATA) + "/seabed/jackson-published-apl2000.csv");
  EXPECT_TRUE(in.good()) << "tests/data/seabed/jackson-published-apl2000.csv missing";
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string source, sed, f, g, sb;
    std::getline(ss, source, ',');
    std::getline(ss, sed, ',');
    std::getline(ss, f, ',');
    std::getline(ss, g, ',');
    std::getline(ss, sb, ',');
    out[{sed, std::stoi(f)}][std::stoi(g)] = std::stod(sb);
  }
  return out;
}

}  // namespace

TEST(JacksonPublished, CoreAgreesWithApl2000WhereBothModelsShould) {
  // TR 9407 Table 2 parameters at M_z 0.5, 1.5, 2.5, 6 (the hyo2 coarse/medium/fine sand and silt sets).
  // Where the two models should agree (jackson-model.md §8): silt, volume-dominated, at 5-80 deg (20 kHz)
  // and 10-90 deg (300 kHz); the sands at 20 kHz from 20 deg up, where the 1994 composite model and the
  // 2000 small-slope model coincide. Below that the 1994 model lies several dB above: not compared.
  // The tolerances are the measured worst differences (docs/model.md) rounded up by 0.1-0.2 dB.
  const auto pub = read_published();
  struct Case {
    const char* sediment;
    double mz;
    int freq_hz;
    int min_deg, max_deg;
    double tol_db;
  };
  const Case cases[] = {
      {"hyo2_silt", 6.0, 20000, 5, 80, 0.2},          {"hyo2_silt", 6.0, 300000, 10, 90, 0.3},
      {"hyo2_fine_sand", 2.5, 20000, 20, 90, 0.7},    {"hyo2_medium_sand", 1.5, 20000, 20, 90, 0.6},
      {"hyo2_coarse_sand", 0.5, 20000, 30, 90, 0.7},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.sediment) + " " + std::to_string(c.freq_hz));
    auto m = JacksonModel::create(params_from_grain_size_phi(c.mz), c.freq_hz, 1500.0);
    ASSERT_TRUE(m.ok());
    const auto it = pub.find({c.sediment, c.freq_hz});
    ASSERT_NE(it, pub.end());
    int compared = 0;
    for (const auto& [deg, sb] : it->second) {
      if (deg < c.min_deg || deg > c.max_deg) continue;
      EXPECT_NEAR(m->terms(deg).core_sb_db, sb, c.tol_db) << deg << " deg";
      ++compared;
    }
    EXPECT_GE(compared, 5);
  }
}

// ---- display alpha (seed Table 4) ----

TEST(DisplayAlpha, ReproducesTable4OrderingAt60Degrees) {
  // Seed Table 4 (alpha %, 60 deg): clay 17.4, mucky 17.3, fine 10.3, medium 7.4, open 6.6, very coarse 6.0,
  // sand-gravel 4.4, rock 4.1: rougher beds are stronger and so less transparent.
  const char* seed_names[] = {"seed-clay", "seed-mucky", "seed-fine-sand", "seed-medium-sand",
                              "seed-open-sand", "seed-very-coarse-sand", "seed-sand-gravel", "seed-rock"};
  const char* catalogue_names[] = {"clay", "silt", "fine-sand", "medium-sand", "coarse-sand", "very-coarse-sand", "sand-gravel", "rock"};
  const double table4[] = {17.4, 17.3, 10.3, 7.4, 6.6, 6.0, 4.4, 4.1};
  // Values: the seed's Table 3 sediments at the fit frequency.
  double prev = 1e9;
  for (int i = 0; i < 8; ++i) {
    SCOPED_TRACE(seed_names[i]);
    auto m = JacksonModel::create(find_sediment(seed_names[i])->params, display_alpha_frequency_hz);
    ASSERT_TRUE(m.ok());
    const double a = display_alpha_percent(m->sb_db(display_alpha_grazing_deg));
    EXPECT_LT(a, prev);  // strictly decreasing, as in Table 4
    prev = a;
    EXPECT_NEAR(a, table4[i], display_alpha_max_table4_error_percent);
  }
  // Ordering: the regression catalogue keeps Table 4's order at every echo-sounder frequency.
  for (double f : {12e3, 24e3, 38e3, 50e3, 100e3, 200e3}) {
    prev = 1e9;
    for (const char* n : catalogue_names) {
      const double a = display_alpha_percent(JacksonModel::create(find_sediment(n)->params, f)->sb_db(60.0));
      EXPECT_LT(a, prev) << n << " at " << f << " Hz";
      prev = a;
    }
  }
  // Bounded and monotone over all S_b.
  EXPECT_EQ(display_alpha_percent(no_return_sb_db), 100.0);
  EXPECT_GT(display_alpha_percent(max_sb_db), 0.0);
  EXPECT_LT(display_alpha_percent(max_sb_db), 1.0);
  EXPECT_GT(display_alpha_percent(-30.0), display_alpha_percent(-20.0));
  EXPECT_EQ(display_alpha_percent(std::nan("")), 100.0);
}

TEST(JacksonSeedTable3, FullPipelineAt38kHzMatchesTheIndependentImplementation) {
  // jackson-model.md §8 "Selected full-pipeline values (dB) at 38 kHz" for the seed's Table 3 rows as
  // printed, from the independent Python implementation (printed to 0.1 dB). This exercises the
  // large-roughness branch (R1), which dominates rock, sand-gravel and the coarse sands here.
  struct Row {
    const char* name;
    double at10, at30, at60, at90;
  };
  const Row rows[] = {
      {"seed-clay", -36.4, -30.1, -27.5, -5.6},          {"seed-mucky", -35.7, -29.9, -27.4, -4.8},
      {"seed-fine-sand", -36.4, -24.9, -22.0, -4.7},     {"seed-medium-sand", -33.0, -24.4, -19.9, -4.8},
      {"seed-open-sand", -38.1, -26.9, -18.6, -7.2},     {"seed-very-coarse-sand", -37.2, -25.7, -17.3, -9.2},
      {"seed-sand-gravel", -37.1, -25.1, -16.4, -9.0},   {"seed-rock", -31.9, -19.2, -12.1, -7.7},
  };
  for (const Row& r : rows) {
    SCOPED_TRACE(r.name);
    auto m = JacksonModel::create(find_sediment(r.name)->params, 38000.0);
    ASSERT_TRUE(m.ok());
    EXPECT_NEAR(m->sb_db(10.0), r.at10, 0.05 + 1e-9);
    EXPECT_NEAR(m->sb_db(30.0), r.at30, 0.05 + 1e-9);
    EXPECT_NEAR(m->sb_db(60.0), r.at60, 0.05 + 1e-9);
    EXPECT_NEAR(m->sb_db(90.0), r.at90, 0.05 + 1e-9);
  }
}
