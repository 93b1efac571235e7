// The daemon's pipeline apart from the engine: bottom detection per ping (core/detection, run on
// every ping's samples since detection gives the sounding), a recording played through
// RecordPlayer (server/replay.hpp: ingest, estimator, ping schedule, engine, detection, NMEA
// output), the work behind `echotwin replay` and echotwind --play at "asap", and what a /metrics
// scrape pays for the process_* families on the io thread.

#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "core/detection/bottom_detector.hpp"
#include "core/echo/engine.hpp"
#include "core/scene/scene.hpp"
#include "protocol/nmea/sentence.hpp"
#include "server/metrics.hpp"
#include "server/replay.hpp"

using namespace echotwin;

namespace {

// An L1 ping of the embedded scene's transducer over 40 m of water, 1000 samples on the 50 m range.
core::Ping l1_ping() {
  core::EchoConfig c;
  c.fidelity = core::Fidelity::l1;
  core::ChannelSettings ch;
  ch.frequency_hz = 50e3;
  ch.beam_width_deg = 30.0;
  ch.range_m = 50.0;
  ch.samples = 1000;
  const auto engine = core::EchoEngine::create(c, core::EchoSetup{{ch}, {}, {}, nullptr, 1});
  core::PingInput in;
  in.transducer = {50.08, -10.05};
  in.transducer_depth_m = 2.5;
  in.seabed_depth_below_surface_m = 42.5;
  in.water.true_sound_speed_mps = 1490.0;
  core::ShipRng rng(1);
  return engine.ping(in, ch, rng);
}

void BM_DetectTracking(benchmark::State& st) {
  const auto p = l1_ping();
  core::BottomDetector d;
  for (auto _ : st) benchmark::DoNotOptimize(d.update(p));
  st.SetItemsProcessed(st.iterations());
}

void BM_DetectOnce(benchmark::State& st) {
  const auto p = l1_ping();
  for (auto _ : st) benchmark::DoNotOptimize(core::BottomDetector::detect_once(p));
  st.SetItemsProcessed(st.iterations());
}

std::string hhmmss(double t_s) {
  const double d = std::fmod(t_s, 86400.0);
  char b[16];
  std::snprintf(b, sizeof b, "%02d%02d%05.2f", static_cast<int>(d / 3600), static_cast<int>(std::fmod(d, 3600) / 60),
                std::fmod(d, 60.0));
  return b;
}

/// minutes of GGA + RMC + HDT at 1 Hz and HDT at 10 Hz, as a bridge simulator sends them, on a
/// ship steaming east at 6 kn through the embedded world.
std::vector<protocol::RecordedDatagram> recording(int minutes) {
  std::vector<protocol::RecordedDatagram> out;
  const double t0 = 1797163200.0;
  for (int i = 0; i < minutes * 600; ++i) {
    const double t = t0 + 0.1 * i;
    std::string bytes = protocol::frame_sentence("HEHDT,90.0,T");
    if (i % 10 == 0) {
      char pos[64];
      const double lon_min = 6.0 - 0.0014 * (t - t0) / 60.0;  // ~3 m/s east, minutes of 10 deg W
      std::snprintf(pos, sizeof pos, "5004.80000,N,010%08.5f,W", lon_min);
      bytes += protocol::frame_sentence("GPGGA," + hhmmss(t) + "," + pos + ",1,10,0.9,0.0,M,50.0,M,,");
      bytes += protocol::frame_sentence("GPRMC," + hhmmss(t) + ",A," + pos + ",6.0,90.0,131226,,,A");
    }
    out.push_back({t + 0.005, "udp://127.0.0.1:4000", "", bytes, 0});
  }
  return out;
}

/// One minute of recording through the daemon's pipeline with the embedded scene's engine (L1):
/// 120 pings, 60 NMEA output ticks, 600 datagrams.
void BM_PlayMinute(benchmark::State& st) {
  const auto in = recording(1);
  const auto scene = core::embedded_default_scene();
  for (auto _ : st) {
    server::ReplayOptions o;
    const auto sum = server::run_replay(scene, in, o, {});
    benchmark::DoNotOptimize(sum.pings);
  }
  st.counters["x_real_time"] = benchmark::Counter(60.0 * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_DetectTracking);
BENCHMARK(BM_DetectOnce);
BENCHMARK(BM_PlayMinute)->Unit(benchmark::kMillisecond);

namespace {

/// Holds n more descriptors open (the soft limit raised to the hard one if need be), as a daemon
/// with n clients connected has.
struct OpenDescriptors {
  std::vector<int> fds;
  explicit OpenDescriptors(std::size_t n) {
    rlimit lim{};
    if (getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur < n + 256) {
      lim.rlim_cur = std::min<rlim_t>(lim.rlim_max, n + 256);
      setrlimit(RLIMIT_NOFILE, &lim);
    }
    for (std::size_t i = 0; i < n; ++i)
      if (const int fd = ::open("/dev/null", O_RDONLY); fd >= 0) fds.push_back(fd);
  }
  ~OpenDescriptors() {
    for (int fd : fds) ::close(fd);
  }
};

}  // namespace

// What one /metrics scrape pays for the process_* families (server/metrics.cpp), with 0 and 10^4
// descriptors open: the count of open descriptors is one stat() of /proc/self/fd on Linux 6.2+.
static void BM_ProcessMetricsScrape(benchmark::State& state) {
  OpenDescriptors held(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    echotwin::server::MetricsText m;
    echotwin::server::write_process_metrics(m);
    benchmark::DoNotOptimize(m);
  }
  state.counters["open_fds"] = echotwin::server::open_fds();
}
BENCHMARK(BM_ProcessMetricsScrape)->Arg(0)->Arg(10000)->Unit(benchmark::kMicrosecond);

// For scale, the walk of /proc/self/fd that kernels before 6.2 fall back to (one entry a descriptor).
static void BM_WalkProcSelfFd(benchmark::State& state) {
  OpenDescriptors held(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    std::error_code ec;
    std::size_t n = 0;
    for (std::filesystem::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end; it.increment(ec)) ++n;
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_WalkProcSelfFd)->Arg(0)->Arg(10000)->Unit(benchmark::kMicrosecond);
