#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/echo/l0_image.hpp"
#include "core/scene/scene.hpp"

using namespace echotwin::core;

namespace {

PingInput flat_input(double depth_below_surface_m, double draft_m = 0.0) {
  PingInput in;
  in.seabed_depth_below_surface_m = depth_below_surface_m;
  in.transducer_depth_m = draft_m;
  in.sediment = "rock";
  return in;
}

ChannelSettings settings(double range_m, int gain, std::size_t samples = 1000) {
  ChannelSettings s;
  s.range_m = range_m;
  s.gain = gain;
  s.samples = samples;
  return s;
}

/// Index of the first sample above the background, or -1.
int first_lit(const Ping& p, float background) {
  for (std::size_t i = 0; i < p.samples_db.size(); ++i)
    if (p.samples_db[i] > background) return static_cast<int>(i);
  return -1;
}
int lit_count(const Ping& p, float background) {
  int n = 0;
  for (float v : p.samples_db) n += v > background;
  return n;
}

L0ImageConfig quiet() {
  L0ImageConfig c;
  c.speckle_dots_at_gain9 = 0.0;
  return c;
}

}  // namespace

TEST(L0Bresenham, EveryOctantIsConnectedAndHitsBothEnds) {
  const int ends[][2] = {{7, 3}, {3, 7}, {-3, 7}, {-7, 3}, {-7, -3}, {-3, -7}, {3, -7}, {7, -3}, {0, 5}, {5, 0}, {0, 0}};
  for (const auto& e : ends) {
    std::vector<std::pair<int, int>> pts;
    bresenham_line(0, 0, e[0], e[1], [&](int x, int y) { pts.emplace_back(x, y); });
    ASSERT_EQ(pts.front(), std::make_pair(0, 0));
    ASSERT_EQ(pts.back(), std::make_pair(e[0], e[1]));
    EXPECT_EQ(static_cast<int>(pts.size()), std::max(std::abs(e[0]), std::abs(e[1])) + 1);
    for (std::size_t i = 1; i < pts.size(); ++i) {
      EXPECT_LE(std::abs(pts[i].first - pts[i - 1].first), 1);
      EXPECT_LE(std::abs(pts[i].second - pts[i - 1].second), 1);
    }
  }
  // The seed's 0 < m <= 1 case: from (0,0) to (8,3), y never leaves the ideal line by more than 1/2.
  bresenham_line(0, 0, 8, 3, [&](int x, int y) { EXPECT_LE(std::abs(y - 3.0 * x / 8.0), 0.5 + 1e-12); });
}

TEST(L0GaussianRows, FollowTheWeightsOfSection221) {
  ShipRng rng(7);
  double sum = 0.0, sum2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const int g = gaussian_weighted_row(0, 399, 120.0, 15.0, uniform01(rng));
    ASSERT_GE(g, 0);
    ASSERT_LE(g, 399);
    sum += g;
    sum2 += double(g) * g;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 120.0, 0.5);
  EXPECT_NEAR(sd, 15.0, 0.5);
  // r = 0 picks the first row with any weight share; r just below 1 the last; clipped windows stay inside.
  EXPECT_EQ(gaussian_weighted_row(10, 20, 15.0, 1e6, 0.0), 10);
  EXPECT_EQ(gaussian_weighted_row(10, 20, 15.0, 1e6, 0.999999), 20);
  EXPECT_EQ(gaussian_weighted_row(0, 50, 5000.0, 1.0, 0.5), 50);  // all weights underflow: nearest row
}

TEST(L0Image, SameSeedSamePingOtherSeedOther) {
  L0ImageEngine a, b, c;
  ShipRng ra(42), rb(42), rc(43);
  const auto in = flat_input(30.0, 2.5);
  for (int i = 0; i < 20; ++i) {
    const Ping pa = a.ping(in, settings(50.0, 7), ra);
    EXPECT_EQ(pa, b.ping(in, settings(50.0, 7), rb));
    if (i == 19) {
      EXPECT_NE(pa.samples_db, c.ping(in, settings(50.0, 7), rc).samples_db);
    }
  }
}

TEST(L0Image, BandStartsAtTheDepthAndRollDividesByCosine) {
  L0ImageEngine e(quiet());
  ShipRng rng(1);
  const float bg = static_cast<float>(quiet().background_db);
  auto in = flat_input(102.5, 2.5);
  Ping p = e.ping(in, settings(200.0, 5, 2000), rng);
  ASSERT_TRUE(p.true_depth_below_transducer_m);
  EXPECT_DOUBLE_EQ(*p.true_depth_below_transducer_m, 100.0);
  EXPECT_NEAR(first_lit(p, bg) * p.range_step_m, 100.0, p.range_step_m);
  EXPECT_EQ(p.fidelity, Fidelity::l0);
  EXPECT_EQ(p.samples_db.size(), 2000u);

  // Seed Fig. 5: 100 m at 10 deg roll reads 101.54 m.
  in.roll_deg = -10.0;
  p = e.ping(in, settings(200.0, 5, 2000), rng);
  EXPECT_NEAR(*p.true_depth_below_transducer_m, 100.0 / std::cos(deg_to_rad(10.0)), 1e-9);
  EXPECT_NEAR(first_lit(p, bg) * p.range_step_m, 101.54, p.range_step_m);

  // A range shift moves the window: the band now sits 60 m into it.
  in.roll_deg = 0.0;
  auto s = settings(50.0, 5, 500);
  s.shift_m = 40.0;
  p = e.ping(in, s, rng);
  EXPECT_DOUBLE_EQ(p.range_start_m, 40.0);
  EXPECT_EQ(first_lit(p, bg), -1);  // 100 m is past 40 + 50 m
  s.shift_m = 80.0;
  p = e.ping(in, s, rng);
  EXPECT_NEAR(p.range_start_m + first_lit(p, bg) * p.range_step_m, 100.0, p.range_step_m);
}

TEST(L0Image, DeviceSoundSpeedSettingScalesTheDepth) {
  L0ImageEngine e(quiet());
  ShipRng rng(1);
  auto in = flat_input(60.0);
  in.water.true_sound_speed_mps = 1500.0;
  auto s = settings(100.0, 5);
  s.sound_speed_setting_mps = 1450.0;
  EXPECT_NEAR(*e.ping(in, s, rng).true_depth_below_transducer_m, 60.0 * 1450.0 / 1500.0, 1e-9);
}

TEST(L0Image, GainStretchesTheBandAndAddsDots) {
  L0ImageConfig c;
  const float bg = static_cast<float>(c.background_db);
  L0ImageEngine e(c);
  ShipRng rng(3);
  const auto in = flat_input(40.0);
  double band[10] = {}, dots[10] = {};
  for (int g : {0, 3, 6, 9}) {
    for (int i = 0; i < 200; ++i) {
      const Ping p = e.ping(in, settings(100.0, g), rng);
      // Lit samples from the band top down, and lit samples above it (speckle only).
      const int top = static_cast<int>(std::lround(40.0 / p.range_step_m));
      int k = top;
      while (k < 1000 && p.samples_db[k] > bg) ++k;
      band[g] += k - top;
      for (int j = 0; j < top - 1; ++j) dots[g] += p.samples_db[j] > bg;
    }
  }
  EXPECT_LT(band[0], band[3]);
  EXPECT_LT(band[3], band[6]);
  EXPECT_LT(band[6], band[9]);
  EXPECT_EQ(dots[0], 0.0);  // gain 0: no speckle dots at all
  EXPECT_LT(dots[3], dots[6]);
  EXPECT_LT(dots[6], dots[9]);
  // The stretch law itself: 0.25 at gain 0, 1 at gain 5, 1.6 at gain 9 (defaults).
  EXPECT_DOUBLE_EQ(l0_gain_stretch(c, 0), 0.25);
  EXPECT_NEAR(l0_gain_stretch(c, 5), 1.0, 1e-12);
  EXPECT_NEAR(l0_gain_stretch(c, 9), 1.6, 1e-12);
  // Higher gain also raises the band's level (gain_db_per_step about gain 5).
  ShipRng r1(9), r2(9);
  const Ping lo = e.ping(in, settings(100.0, 2), r1), hi = e.ping(in, settings(100.0, 8), r2);
  const int top = static_cast<int>(std::lround(40.0 / lo.range_step_m));
  EXPECT_NEAR(hi.samples_db[top] - lo.samples_db[top], 6 * c.gain_db_per_step, 1e-4);
}

TEST(L0Image, SedimentAlphaShadesTheBand) {
  // Seed §3.2 / Table 4: at 60 deg rock is the least transparent and clay the most.
  L0ImageEngine e60(quiet());
  EXPECT_GT(e60.sediment_opacity("rock"), e60.sediment_opacity("medium-sand"));
  EXPECT_GT(e60.sediment_opacity("medium-sand"), e60.sediment_opacity("clay"));
  EXPECT_NEAR(e60.sediment_opacity("clay"), 1.0 - 0.174, 0.011);  // Table 4: 17.4 %, fit within 1.1 points
  EXPECT_NEAR(e60.sediment_opacity("rock"), 1.0 - 0.041, 0.011);
  EXPECT_EQ(e60.sediment_opacity("no-such-sediment"), e60.sediment_opacity(quiet().default_sediment));

  // Seed Figs. 9-10: the band brightens with the grazing angle; at 0 deg there is no return at all.
  double previous = -1.0;
  for (double g : {0.0, 30.0, 60.0, 90.0}) {
    L0ImageConfig c = quiet();
    c.grazing_deg = g;
    L0ImageEngine e(c);
    const double o = e.sediment_opacity("clay");
    if (g == 0.0) {
      EXPECT_EQ(o, 0.0);
    }
    EXPECT_GT(o, previous - 1e-12);
    previous = o;
    ShipRng rng(5);
    auto in = flat_input(20.0);
    in.sediment = "clay";
    const Ping p = e.ping(in, settings(50.0, 5), rng);
    EXPECT_EQ(lit_count(p, static_cast<float>(c.background_db)) > 0, g > 0.0) << g;
  }
}

TEST(L0Image, NoiseSourcesLandNearTheirMean) {
  L0ImageConfig c = quiet();
  c.segments = {{{0, 0, -200}, {0, 0, -200}, {0, 0, -200}}};
  c.noise.push_back({"fish", 5.0, 25.0, 15.0, 1.0, 30, 1.0, -12.0, false});
  L0ImageEngine e(c);
  ShipRng rng(11);
  PingInput in;  // no seabed: only the fish
  const Ping p = e.ping(in, settings(50.0, 5, 500), rng);
  EXPECT_FALSE(p.true_depth_below_transducer_m);
  int lit = 0;
  for (std::size_t i = 0; i < p.samples_db.size(); ++i) {
    if (p.samples_db[i] <= c.background_db) continue;
    ++lit;
    const double r = p.range_start_m + i * p.range_step_m;
    EXPECT_GE(r, 5.0 - 1e-9);
    EXPECT_LE(r, 25.0);
    EXPECT_NEAR(r, 15.0, 4.0);  // 4 sigma
    EXPECT_FLOAT_EQ(p.samples_db[i], -12.0f);
  }
  EXPECT_GT(lit, 5);
  // A source that never shows draws nothing.
  c.noise[0].per_ping_probability = 0.0;
  L0ImageEngine never(c);
  EXPECT_EQ(lit_count(never.ping(in, settings(50.0, 5, 500), rng), static_cast<float>(c.background_db)), 0);
}

TEST(L0Image, StaysFiniteAcrossTheWholeParameterRange) {
  L0ImageConfig c;
  c.noise.push_back({"bubbles", 0.0, 8.0, 0.0, 3.0, 40, 0.5, -6.0, true});
  L0ImageEngine e(c);
  ShipRng rng(99);
  for (double depth : {0.5, 1.0, 2.0, 19.9, 200.0, 1000.0, 6000.0, 1e7})
    for (double roll : {-45.0, -10.0, 0.0, 10.0, 45.0, 90.0, 179.0})
      for (double range : {5.0, 20.0, 200.0, 800.0})
        for (int gain : {-3, 0, 5, 9, 12})
          for (std::size_t n : {1u, 16u, 1000u}) {
            auto in = flat_input(depth, 0.3);
            in.roll_deg = roll;
            const Ping p = e.ping(in, settings(range, gain, n), rng);
            ASSERT_EQ(p.samples_db.size(), n);
            for (float v : p.samples_db) ASSERT_TRUE(std::isfinite(v));
            if (p.true_depth_below_transducer_m) {
              ASSERT_TRUE(std::isfinite(*p.true_depth_below_transducer_m));
            }
          }
  // Transducer at or below the seabed: no depth, no band.
  EXPECT_FALSE(l0_drawn_depth_m(flat_input(2.0, 2.0), settings(20.0, 5)));
}

TEST(L0Image, SceneKeyIsStrict) {
  const std::string ok = R"({"schema":"echotwin.scene/1","l0_image":{"grazing_deg":30,
    "noise":[{"name":"fish","from_m":5,"to_m":20,"mu_m":12,"sigma_m":2,"pixels":50}]}})";
  const Scene s = parse_scene(ok, "t.json", ".");
  EXPECT_EQ(s.l0_image.grazing_deg, 30.0);
  ASSERT_EQ(s.l0_image.noise.size(), 1u);
  EXPECT_EQ(s.l0_image.noise[0].pixels, 50);
  try {
    parse_scene(R"({"schema":"echotwin.scene/1","l0_image":{"noise":[{"colour":1}]}})", "t.json", ".");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.pointer(), "/l0_image/noise/0/colour");
  }
  EXPECT_THROW(parse_scene(R"({"schema":"echotwin.scene/1","l0_image":{"segments":[]}})", "t.json", "."), SceneError);
  EXPECT_THROW(parse_scene(R"({"schema":"echotwin.scene/1","l0_image":{"default_sediment":"cheese"}})", "t.json", "."),
               SceneError);
}
