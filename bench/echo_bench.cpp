// Echo engine: pings per second per fidelity level at 1000 samples per ping (one core), and the
// one-off cost of building a scene's tables. The ping: 50 kHz, 30 deg, 0.6 ms, 100 m range scale,
// medium sand at 60 m, 3 deg roll, 2 deg slope; L2 adds Rayleigh speckle, one layer, scattered
// fish, bubbles and interference; L3 uses 20000 scatterers per ping.

#include <benchmark/benchmark.h>

#include "core/echo/engine.hpp"
#include "core/echo/footprint.hpp"

using namespace echotwin::core;

namespace {

PingInput input() {
  PingInput in;
  in.transducer = {43.0, 5.0};
  in.transducer_depth_m = 2.5;
  in.seabed_depth_below_surface_m = 62.5;
  in.roll_deg = 3.0;
  in.slope_deg = 2.0;
  in.slope_azimuth_deg = 45.0;
  in.speed_mps = 5.0;
  in.water.true_sound_speed_mps = 1490.0;
  return in;
}

ChannelSettings settings() {
  ChannelSettings ch;
  ch.frequency_hz = 50e3;
  ch.beam_width_deg = 30.0;
  ch.pulse_length_s = 0.6e-3;
  ch.range_m = 100.0;
  ch.samples = 1000;
  return ch;
}

EchoConfig config(Fidelity f) {
  EchoConfig c;
  c.fidelity = f;
  if (f != Fidelity::l1) {
    c.phenomena.layers = {VolumeLayer{}};
    c.phenomena.fish = FishConfig{};
    c.phenomena.fish->density_per_m3 = 1e-4;
    c.phenomena.bubbles = BubblesConfig{};
    c.phenomena.interference = InterferenceConfig{};
  }
  if (f == Fidelity::l2) c.phenomena.speckle = SpeckleConfig{};
  return c;
}

void BM_Ping(benchmark::State& st, Fidelity f) {
  const auto engine = EchoEngine::create(config(f), EchoSetup{{settings()}, {}, {}, nullptr, 1});
  const auto ch = settings();
  ShipRng rng(1);
  PingInput in = input();
  for (auto _ : st) {
    in.t_s += 0.5;
    in.ping_number++;
    benchmark::DoNotOptimize(engine.ping(in, ch, rng));
  }
  st.SetItemsProcessed(st.iterations());
}

void BM_FootprintTable(benchmark::State& st) {
  double ka = 5.0;
  for (auto _ : st) {
    FootprintTable t(ka, -60.0);
    benchmark::DoNotOptimize(t.row(0));
    ka += 0.01;
  }
}

}  // namespace

BENCHMARK_CAPTURE(BM_Ping, L1, Fidelity::l1);
BENCHMARK_CAPTURE(BM_Ping, L2, Fidelity::l2);
BENCHMARK_CAPTURE(BM_Ping, L3, Fidelity::l3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FootprintTable)->Unit(benchmark::kMillisecond)->Iterations(3);
