// BackscatterTable against the exact model: the error budget of the issue (< 0.05 dB from 0.01 to
// 90 deg, every catalogue sediment, 10-400 kHz) measured at every cell's midpoint and quarter points,
// where linear interpolation errs most. The worst case is printed for docs/model.md.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/seabed/backscatter_table.hpp"

using namespace echotwin::core;

namespace {

const double table_frequencies_hz[] = {10e3, 12e3, 15e3, 18e3, 24e3, 30e3, 38e3, 50e3, 70e3,
                                       100e3, 120e3, 150e3, 200e3, 250e3, 300e3, 400e3};

}  // namespace

TEST(BackscatterTable, WithinFiveHundredthsOfADecibelOfExactEverywhere) {
  double worst = 0.0;
  std::string worst_where;
  for (const Sediment& s : sediment_catalogue()) {
    for (const double f : table_frequencies_hz) {
      auto m = JacksonModel::create(s.params, f);
      ASSERT_TRUE(m.ok()) << s.name;
      const BackscatterTable t(*m);
      const std::vector<double> nodes = t.node_angles_deg();
      double case_worst = 0.0, case_at = 0.0;
      for (std::size_t i = 0; i + 1 < nodes.size(); ++i) {
        for (const double w : {0.25, 0.5, 0.75}) {
          const double g = nodes[i] + w * (nodes[i + 1] - nodes[i]);
          if (g < 0.01) continue;
          const double err = std::abs(t.sb_db(g) - m->sb_db(g));
          if (err > case_worst) {
            case_worst = err;
            case_at = g;
          }
        }
      }
      // The nodes themselves (float storage) and the exact ends.
      for (const double g : {0.01, 8.0, 45.0, 89.99, 90.0}) case_worst = std::max(case_worst, std::abs(t.sb_db(g) - m->sb_db(g)));
      EXPECT_LT(case_worst, 0.05) << s.name << " " << f << " Hz at " << case_at << " deg";
      if (case_worst > worst) {
        worst = case_worst;
        worst_where = s.name + " " + std::to_string(static_cast<int>(f)) + " Hz " + std::to_string(case_at) + " deg";
      }
    }
  }
  std::printf("[ table ] worst |table - exact| = %.4f dB (%s)\n", worst, worst_where.c_str());
}

TEST(BackscatterTable, SameConventionsAsTheModel) {
  auto m = JacksonModel::create(find_sediment("medium-sand")->params, 38000.0);
  ASSERT_TRUE(m.ok());
  const BackscatterTable t(*m);
  for (double g : {0.0, -5.0, 180.0, 1e9, std::nan("")}) EXPECT_EQ(t.sb_db(g), no_return_sb_db) << g;
  EXPECT_NEAR(t.sb_db(120.0), t.sb_db(60.0), 1e-12);  // mirrored like the model
  EXPECT_NEAR(t.sb_db(170.0), t.sb_db(10.0), 1e-12);
  EXPECT_DOUBLE_EQ(t.sb_db(1e-5), m->sb_db(1e-5));  // below the grid: exact
  EXPECT_NEAR(t.sb_db(90.0), m->sb_db(90.0), 1e-4);
  EXPECT_NEAR(t.sb_db(90.0 + 1e-13), m->sb_db(90.0), 1e-4);
  EXPECT_GT(t.size(), 1000u);
}
