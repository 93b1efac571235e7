// NMEA parse throughput on a mixed real log: every non-comment line of the gpsd logs in
// tests/data/nmea/gpsd-logs (sorted by file name), the same text docs/performance.md feeds to
// gpsdecode. Items per second = sentences (lines) per second.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/ship/own_ship.hpp"
#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"

namespace fs = std::filesystem;
using namespace echotwin::protocol;

namespace {

const std::vector<std::string>& mixed_log() {
  static const std::vector<std::string> lines = [] {
    const fs::path dir = fs::path(__FILE__).parent_path() / ".." / "tests" / "data" / "nmea" / "gpsd-logs";
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".log") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::vector<std::string> out;
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      std::string line;
      while (std::getline(in, line))
        if (!line.empty() && line[0] != '#') out.push_back(line + "\n");
    }
    return out;
  }();
  return lines;
}

// Framing + TAG/-450 handling + checksum + the sentence decoder: what a datagram costs to parse.
void BM_ParseDatagram(benchmark::State& state) {
  const auto& lines = mixed_log();
  std::size_t decoded = 0;
  for (auto _ : state) {
    for (const auto& l : lines) {
      for_each_sentence(l, FrameOptions{}, [&](Result<TaggedSentence>&& r) {
        if (!r) return;
        auto d = decode_sentence(r->sentence);
        if (d) ++decoded;
        benchmark::DoNotOptimize(d);
      });
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * lines.size()));
  state.counters["decoded_share"] = static_cast<double>(decoded) / static_cast<double>(state.iterations() * lines.size());
}
BENCHMARK(BM_ParseDatagram);

// The same plus the estimator update, i.e. the daemon's whole per-sentence input path.
void BM_ParseAndEstimate(benchmark::State& state) {
  const auto& lines = mixed_log();
  echotwin::core::OwnShipTracker tracker;
  for (auto _ : state) {
    for (const auto& l : lines) {
      for_each_sentence(l, FrameOptions{}, [&](Result<TaggedSentence>&& r) {
        if (!r) return;
        auto d = decode_sentence(r->sentence);
        if (!d) return;
        const echotwin::core::SourceInfo src{{}, {}, r->sentence.talker, decoded_kind(*d)};
        tracker.observe(observations_of(*d), src, 0.0);
      });
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * lines.size()));
}
BENCHMARK(BM_ParseAndEstimate);

}  // namespace
