// Jackson / APL-UW seabed backscatter: ns per evaluation, exact against table, and table build time.
// Angles cycle through a fixed pseudo-random set over (0, 90] deg so the branch predictor and cache see
// what the echo engine would (many incidence angles per ping), not one repeated angle.

#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <vector>

#include "core/seabed/backscatter_table.hpp"
#include "core/seabed/jackson.hpp"

using namespace echotwin::core;

namespace {

std::vector<double> angles() {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.01, 90.0);
  std::vector<double> a(4096);
  for (auto& x : a) x = u(rng);
  return a;
}

const JacksonModel& model_for(const char* name, double f) {
  static std::vector<std::unique_ptr<JacksonModel>> keep;
  keep.push_back(std::make_unique<JacksonModel>(*JacksonModel::create(find_sediment(name)->params, f)));
  return *keep.back();
}

void BM_Exact(benchmark::State& st, const char* name) {
  const JacksonModel& m = model_for(name, 38000.0);
  const auto a = angles();
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(m.sb_db(a[i++ & 4095]));
  }
  st.SetItemsProcessed(st.iterations());
}

void BM_Table(benchmark::State& st, const char* name) {
  const BackscatterTable t(model_for(name, 38000.0));
  const auto a = angles();
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(t.sb_db(a[i++ & 4095]));
  }
  st.SetItemsProcessed(st.iterations());
}

void BM_PerCallExact(benchmark::State& st) {
  // Constants rebuilt on every call: what a caller without a JacksonModel pays.
  const SedimentParams p = find_sediment("medium-sand")->params;
  const auto a = angles();
  std::size_t i = 0;
  for (auto _ : st) benchmark::DoNotOptimize(jackson_sb_db(p, 38000.0, a[i++ & 4095]));
}

void BM_TableBuild(benchmark::State& st, const char* name) {
  const JacksonModel& m = model_for(name, 38000.0);
  for (auto _ : st) {
    BackscatterTable t(m);
    benchmark::DoNotOptimize(t.sb_db(45.0));
  }
}

}  // namespace

BENCHMARK_CAPTURE(BM_Exact, fine_sand, "fine-sand");
BENCHMARK_CAPTURE(BM_Exact, rock, "rock");
BENCHMARK_CAPTURE(BM_Table, fine_sand, "fine-sand");
BENCHMARK_CAPTURE(BM_Table, rock, "rock");
BENCHMARK(BM_PerCallExact);
BENCHMARK_CAPTURE(BM_TableBuild, fine_sand, "fine-sand")->Unit(benchmark::kMillisecond);
