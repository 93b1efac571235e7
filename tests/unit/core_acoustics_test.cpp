// Sound speed, absorption, piston beam, noise: check values from ../shared/reference/acoustics.md
// §1.1-1.4 (which quotes the implementations they come from).

#include <gtest/gtest.h>

#include <cmath>

#include "core/acoustics/acoustics.hpp"

using namespace echotwin::core;

TEST(Acoustics, MackenzieMatchesTheReferenceTable) {
  // acoustics.md §1.2, S = 35, D = 10 m.
  const double t[] = {0, 5, 10, 15, 20, 25, 30};
  const double c[] = {1449.1, 1470.8, 1490.0, 1506.9, 1521.6, 1534.5, 1545.5};
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(mackenzie_sound_speed_mps(t[i], 35.0, 10.0), c[i], 0.06) << t[i];
  // Salinity and depth raise the speed.
  EXPECT_GT(mackenzie_sound_speed_mps(10, 36, 10), mackenzie_sound_speed_mps(10, 35, 10));
  EXPECT_GT(mackenzie_sound_speed_mps(10, 35, 1000), mackenzie_sound_speed_mps(10, 35, 10) + 15.0);
}

TEST(Acoustics, FrancoisGarrisonCheckValues) {
  // Values of the reference implementation quoted in acoustics.md §1.3.
  EXPECT_NEAR(francois_garrison_db_per_km(100e3, 10, 35, 0), 33.6, 0.1);
  EXPECT_NEAR(francois_garrison_db_per_km(10e3, 0, 35, 0), 1.29, 0.01);
  // Table (D = 0, pH 8, S 35).
  EXPECT_NEAR(francois_garrison_db_per_km(50e3, 10, 35, 0), 15.4, 0.1);
  EXPECT_NEAR(francois_garrison_db_per_km(200e3, 10, 35, 0), 54.5, 0.2);
  EXPECT_NEAR(francois_garrison_db_per_km(38e3, 10, 35, 0), 10.2, 0.1);
  EXPECT_NEAR(francois_garrison_db_per_km(200e3, 25, 35, 0), 86.4, 0.3);
  // Brackish water (S = 5, 10 C).
  EXPECT_NEAR(francois_garrison_db_per_km(50e3, 10, 5, 0), 2.9, 0.1);
  EXPECT_NEAR(francois_garrison_db_per_km(200e3, 10, 5, 0), 18.9, 0.2);
  // Depth: at 50 kHz the MgSO4 term dominates and carries P2 = 1 - 1.37e-4 D + 6.2e-9 D^2, so
  // 1 km of depth takes 13 % off (acoustics.md's "< 5 % over 1 km" holds only where boric acid or
  // pure water dominate).
  const double a0 = francois_garrison_db_per_km(50e3, 10, 35, 0), a1 = francois_garrison_db_per_km(50e3, 10, 35, 1000);
  EXPECT_NEAR(a1 / a0, 0.87, 0.02);
}

TEST(Acoustics, PistonBeamWidthsAndBeamAngle) {
  // acoustics.md §1.4 table: 50 kHz with a 10 cm piston -> 17.7 deg one-way, psi -12.7 dB.
  const double ka = piston_ka_from_diameter(0.10, 50e3, 1500.0);
  EXPECT_NEAR(piston_beam_width_deg(ka), 17.7, 0.15);
  EXPECT_NEAR(10 * std::log10(piston_equivalent_beam_angle_sr(ka)), -12.7, 0.15);
  EXPECT_NEAR(piston_beam_width_deg(piston_ka_from_diameter(0.05, 200e3, 1500.0)), 8.8, 0.1);
  // Round trip beam width -> ka -> beam width.
  for (double w : {3.0, 7.0, 12.5, 30.0, 45.0}) EXPECT_NEAR(piston_beam_width_deg(piston_ka_from_beam_width(w)), w, 1e-9);
  // The -3 dB point is -3 dB one way and -6 dB two way.
  const double k = piston_ka_from_beam_width(12.0);
  EXPECT_NEAR(20 * std::log10(piston_directivity(k, 6.0 * M_PI / 180)), -3.0, 1e-9);
  const BeamPattern bp(k, -60.0);
  EXPECT_NEAR(10 * std::log10(bp.two_way(6.0 * M_PI / 180)), -6.0, 0.01);
  EXPECT_NEAR(bp.two_way(0.0), 1.0, 1e-6);
  // Floor behind the baffle and far off axis.
  EXPECT_NEAR(10 * std::log10(bp.two_way(2.0)), -60.0, 1e-3);
  // Simrad convention check (acoustics.md §1.4): 7.07 deg one-way <-> psi -20.7 dB.
  EXPECT_NEAR(10 * std::log10(piston_equivalent_beam_angle_sr(piston_ka_from_beam_width(7.07))), -20.7, 0.1);
  // Closed form 5.78/(ka)^2: to 1 % for ka >= 10; at ka = 4 the baffled integral is 6 % above it
  // (acoustics.md quotes < 1 % for ka >= 4, which this integral does not reproduce).
  for (double kk : {10.0, 30.0}) EXPECT_NEAR(piston_equivalent_beam_angle_sr(kk) * kk * kk / 5.78, 1.0, 0.01);
  EXPECT_NEAR(piston_equivalent_beam_angle_sr(4.0) * 16.0 / 5.78, 1.06, 0.01);
  // First side lobe: -17.6 dB one way (acoustics.md §1.4), i.e. -35 dB in the two-way table.
  const double ka10 = 10.0;
  const BeamPattern wide(ka10, -90.0);
  double lobe = 0;
  for (double x = 3.9; x < 7.0; x += 1e-3) lobe = std::max(lobe, wide.two_way(std::asin(x / ka10)));
  EXPECT_NEAR(10 * std::log10(lobe), -2 * 17.6, 0.2);
}

TEST(Acoustics, SourceLevelNoiseAndSpreading) {
  // acoustics.md §1.1 typical numbers: 1 kW, eta 0.5, DI 15.9 dB -> SL ~ 214 dB.
  EXPECT_NEAR(source_level_db(1000, 0.5, 15.9), 214.0, 0.5);
  EXPECT_NEAR(piston_directivity_index_db(6.2), 15.85, 0.01);
  // Ambient noise, 5 m/s wind: 32.8 dB/Hz at 50 kHz, 31.4 dB/Hz at 200 kHz (thermal dominates).
  EXPECT_NEAR(ambient_noise_spectrum_db(50e3, 5.0), 32.8, 0.2);
  EXPECT_NEAR(ambient_noise_spectrum_db(200e3, 5.0), 31.4, 0.2);
  EXPECT_NEAR(transmission_loss_db(100.0, 0.0154), 40.0 + 1.54, 1e-9);
  EXPECT_TRUE(std::isfinite(transmission_loss_db(0.0, 0.01)));
}
