// L2 speckle belongs to the seabed and water under the footprint, not to the ping
// (acoustics.md §1.11): a stationary ship sees the same realisation ping after ping, a ship that
// moves a footprint or more between pings sees a new one, and the realisation is a function of the
// engine's seed (EchoSetup::seed), not of how many pings came before.

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "core_echo_test_util.hpp"

using namespace echotwin::core;
using namespace echotwin::core::testing;

namespace {

EchoConfig speckle_config() {
  EchoConfig c;
  c.fidelity = Fidelity::l2;
  c.phenomena.speckle = SpeckleConfig{};
  VolumeLayer layer;  // a strong diffuse layer: 15-35 m, far above the noise
  layer.depth_m = 25.0;
  layer.thickness_m = 20.0;
  layer.sv_db = -45.0;
  c.phenomena.layers = {layer};
  return c;
}

// 50 kHz, 12 deg: at 40 m the footprint is 2 * 40 * tan 6 deg = 8.4 m across.
ChannelSettings speckle_channel() { return channel(50e3, 12, 0.3e-3, 0.0, 50.0, 1000); }

PingInput at_north(double north_m) {
  PingInput in = flat_input(40.0);
  in.transducer.lat_deg += north_m / m_per_deg;
  return in;
}

/// Correlation of the dB samples inside the layer (17-33 m) of two pings.
double layer_correlation(const Ping& a, const Ping& b) {
  std::vector<double> x, y;
  for (std::size_t k = 0; k < a.samples_db.size(); ++k) {
    const double r = a.range_start_m + static_cast<double>(k) * a.range_step_m;
    if (r < 17.0 || r > 33.0) continue;
    x.push_back(a.samples_db[k]);
    y.push_back(b.samples_db[k]);
  }
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / x.size(), my = std::accumulate(y.begin(), y.end(), 0.0) / y.size();
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

}  // namespace

TEST(EchoSpeckle, StationaryShipKeepsItsRealisation) {
  const auto e = EchoEngine::create(speckle_config());
  ShipRng rng(1);
  const auto ch = speckle_channel();
  const Ping first = e.ping(at_north(0.0), ch, rng);
  for (int i = 0; i < 5; ++i) {
    const Ping later = e.ping(at_north(0.0), ch, rng);
    EXPECT_GT(layer_correlation(first, later), 0.99) << i;  // only the noise's draws differ
  }
  // It is speckle: the layer's samples spread by several dB.
  double lo = 1e9, hi = -1e9;
  for (std::size_t k = 340; k < 660; ++k) lo = std::min<double>(lo, first.samples_db[k]), hi = std::max<double>(hi, first.samples_db[k]);
  EXPECT_GT(hi - lo, 10.0);
}

TEST(EchoSpeckle, DecorrelatesOverAFootprint) {
  const auto e = EchoEngine::create(speckle_config());
  ShipRng rng(1);
  const auto ch = speckle_channel();
  double near_sum = 0, far_sum = 0;
  const int pairs = 20;
  for (int i = 0; i < pairs; ++i) {
    const double x = 100.0 * i;
    const Ping a = e.ping(at_north(x), ch, rng);
    // A tenth of a footprint: still mostly the same seabed.
    near_sum += layer_correlation(a, e.ping(at_north(x + 0.8), ch, rng));
    // Three footprints: a new realisation.
    far_sum += layer_correlation(a, e.ping(at_north(x + 25.0), ch, rng));
  }
  EXPECT_GT(near_sum / pairs, 0.75);
  EXPECT_LT(std::fabs(far_sum / pairs), 0.15);
}

TEST(EchoSpeckle, RollMovesTheFootprintToo) {
  // 10 deg of roll at 40 m puts the footprint's centre 7 m to the side: new speckle.
  const auto e = EchoEngine::create(speckle_config());
  ShipRng rng(1);
  const auto ch = speckle_channel();
  double sum = 0;
  for (int i = 0; i < 10; ++i) {
    PingInput in = at_north(100.0 * i);
    const Ping level = e.ping(in, ch, rng);
    in.roll_deg = 10.0;
    sum += layer_correlation(level, e.ping(in, ch, rng));
  }
  EXPECT_LT(sum / 10, 0.4);
}

TEST(EchoSpeckle, RealisationIsAFunctionOfTheSeed) {
  EchoSetup s5, s6;
  s5.seed = 5;
  s6.seed = 6;
  const auto a = EchoEngine::create(speckle_config(), s5), b = EchoEngine::create(speckle_config(), s5);
  const auto c = EchoEngine::create(speckle_config(), s6);
  const auto ch = speckle_channel();
  ShipRng ra(9), rb(9), rc(9);
  const Ping pa = a.ping(at_north(0.0), ch, ra), pb = b.ping(at_north(0.0), ch, rb), pc = c.ping(at_north(0.0), ch, rc);
  EXPECT_EQ(pa, pb);
  EXPECT_LT(layer_correlation(pa, pc), 0.5);
  // ... and not of the ping count: a generator advanced by other pings gives the same speckle.
  ShipRng advanced(9);
  for (int i = 0; i < 3; ++i) a.ping(at_north(500.0), ch, advanced);
  EXPECT_GT(layer_correlation(pa, a.ping(at_north(0.0), ch, advanced)), 0.99);
}

TEST(EchoSpeckle, KTextureKeepsTheMeanLevelForEveryShape) {
  // K speckle = exponential speckle times a Gamma(nu, 1/nu) texture of mean 1, so its mean
  // intensity is the Rayleigh (and L1) one for every allowed nu. The texture nodes are one pulse
  // (22.5 cm) apart along the beam and per footprint cell: inside the 17-33 m layer about 70 per
  // ping, 400 places three footprints apart: N ~ 28 000 independent nodes. The intensity's relative
  // variance is 2 (1 + 1/nu) - 1, so the mean's relative SE is sqrt((1 + 2/nu) / N): 2.7 % at
  // nu = 0.05, and 3 SE is 0.35 dB. The Wilson-Hilferty texture it replaces lost 1.2-3.3 dB here.
  for (double nu : {0.05, 0.1, 0.3, 1.0, 10.0}) {
    EchoConfig c = speckle_config();
    c.phenomena.speckle->k_distributed = true;
    c.phenomena.speckle->k_shape = nu;
    EchoSetup setup;
    setup.seed = 5;
    const auto k = EchoEngine::create(c, setup);
    c.phenomena.speckle.reset();
    const auto mean_engine = EchoEngine::create(c);
    ShipRng rng(2);
    const Ping ref = mean_engine.ping(at_north(0.0), speckle_channel(), rng);
    double got = 0.0, want = 0.0;
    int nodes = 0;
    for (int i = 0; i < 400; ++i) {
      const Ping p = k.ping(at_north(25.0 * i), speckle_channel(), rng);
      for (std::size_t s = 0; s < p.samples_db.size(); ++s) {
        const double r = p.range_start_m + static_cast<double>(s) * p.range_step_m;
        if (r < 17.0 || r > 33.0) continue;
        got += std::pow(10.0, p.samples_db[s] / 10.0);
        want += std::pow(10.0, ref.samples_db[s] / 10.0);
      }
      nodes += 70;
    }
    const double tol_db = 10.0 * std::log10(1.0 + 3.0 * std::sqrt((1.0 + 2.0 / nu) / nodes));
    EXPECT_NEAR(10.0 * std::log10(got / want), 0.0, tol_db) << "nu = " << nu;
  }
}
