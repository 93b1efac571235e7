// bus_load: soundings and echogram lines per second across two processes, and their latency
// p50/p99, on the DDS bus (Cyclone, the adapter's topics and QoS) beside the same data over our TCP
// publishers (the daemon's NmeaTcpServer fan-out for DPT+DBT, and Ping-protocol profile6_t frames
// through the same fan-out). docs/performance.md "DDS bus" has the figures.
//
// Each case forks: the child publishes `count` messages at `rate_hz` (0 = as fast as it can) and
// records each send time (CLOCK_REALTIME) in shared memory; the parent receives, and matches each
// message to its send time by its number (DDS: ping_number; TCP: order, which TCP keeps).
// Run with CYCLONEDDS_URI pointing at a loopback-only configuration (docs/operations.md).
//
//   bus_load [--count N] [--rate-hz R] [--samples S] [--ships K]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "protocol/ping/frame.hpp"
#include "protocol/ping/messages.hpp"
#include "server/bus/adapter.hpp"
#include "server/bus/dds.hpp"
#include "server/hub.hpp"
#include "server/net.hpp"

namespace b = echotwin::bus;
namespace srv = echotwin::server;

namespace {

struct Options {
  long count = 2000;
  double rate_hz = 200.0;
  std::size_t samples = 1000;
  int ships = 4;
};

double now_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Result {
  std::string name;
  long sent = 0, received = 0;
  double seconds = 0.0;  ///< first send to last receipt
  double p50_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
};

void print(const Result& r, const Options& o) {
  std::printf("| %-40s | %6.0f | %6ld | %6ld | %9.0f | %7.3f | %7.3f | %7.3f |\n", r.name.c_str(), o.rate_hz, r.sent,
              r.received, r.seconds > 0 ? static_cast<double>(r.received) / r.seconds : 0.0, r.p50_ms, r.p99_ms,
              r.max_ms);
  std::fflush(stdout);
}

Result summarise(std::string name, const double* sent_at, long sent, const std::vector<std::pair<long, double>>& got) {
  Result r;
  r.name = std::move(name);
  r.sent = sent;
  r.received = static_cast<long>(got.size());
  std::vector<double> lat;
  double last = 0.0;
  for (const auto& [i, t] : got) {
    if (i >= 0 && i < sent && sent_at[i] > 0) lat.push_back((t - sent_at[i]) * 1e3);
    last = std::max(last, t);
  }
  if (!lat.empty()) {
    std::sort(lat.begin(), lat.end());
    r.p50_ms = lat[lat.size() / 2];
    r.p99_ms = lat[std::min(lat.size() - 1, lat.size() * 99 / 100)];
    r.max_ms = lat.back();
  }
  if (sent > 0 && sent_at[0] > 0) r.seconds = last - sent_at[0];
  return r;
}

/// Paces the i-th send (rate 0 = no pacing).
void pace(double t0, long i, double rate_hz) {
  if (rate_hz <= 0) return;
  const double due = t0 + static_cast<double>(i) / rate_hz;
  const double wait = due - now_s();
  if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
}

std::vector<float> echo_samples(std::size_t n, long i) {
  std::vector<float> v(n);
  for (std::size_t k = 0; k < n; ++k) v[k] = static_cast<float>(-60.0 + 50.0 * std::exp(-std::pow((double(k) - 400.0 - double(i % 50)) / 8.0, 2)));
  return v;
}

// --- DDS -----------------------------------------------------------------------------------------

Result dds_case(const Options& o, bool echogram, double* sent_at) {
  const std::string partition = "bus-load-" + std::to_string(getpid()) + (echogram ? "-e" : "-s");
  const b::BusConfig cfg{0, partition};
  const b::Topic topic = echogram ? b::Topic::echogram_line : b::Topic::sounding;
  std::fill(sent_at, sent_at + o.count, 0.0);
  const pid_t child = fork();
  if (child == 0) {
    b::Participant p(cfg);
    const dds_entity_t w = p.writer(topic);
    dds_publication_matched_status_t st{};
    for (int k = 0; k < 500 && st.current_count == 0; ++k) {  // up to 5 s for the reader to match
      dds_get_publication_matched_status(w, &st);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::vector<std::string> ships;
    for (int k = 0; k < o.ships; ++k) ships.push_back("OWN" + std::to_string(k + 1));
    const std::string sensor = "ES1", sediment = "sand", none = "";
    const double t0 = now_s();
    for (long i = 0; i < o.count; ++i) {
      pace(t0, i, o.rate_hz);
      const std::string& ship = ships[static_cast<std::size_t>(i) % ships.size()];
      if (echogram) {
        const auto e = srv::bus::echogram_bytes(echo_samples(o.samples, i));  // the adapter's encoding, timed too
        echotwin_bus_EchogramLine l{};
        l.ship_id = b::cstr(ship);
        l.sensor_id = b::cstr(sensor);
        l.ping_number = static_cast<std::uint64_t>(i);
        l.t_s = now_s();
        l.frequency_hz = 50000;
        l.range_step_m = 0.05;
        l.min_db = e.min_db;
        l.max_db = e.max_db;
        l.samples._length = l.samples._maximum = static_cast<std::uint32_t>(e.samples.size());
        l.samples._buffer = const_cast<std::uint8_t*>(e.samples.data());
        sent_at[i] = now_s();
        dds_write(w, &l);
      } else {
        echotwin_bus_Sounding s{};
        s.ship_id = b::cstr(ship);
        s.sensor_id = b::cstr(sensor);
        s.ping_number = static_cast<std::uint64_t>(i);
        s.t_s = now_s();
        s.depth_below_transducer_m = 20.0 + 0.01 * static_cast<double>(i % 100);
        s.sediment = b::cstr(sediment);
        s.no_depth = b::cstr(none);
        sent_at[i] = now_s();
        dds_write(w, &s);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let reliable repairs finish
    _exit(0);
  }
  std::vector<std::pair<long, double>> got;
  got.reserve(static_cast<std::size_t>(o.count));
  {
    b::Participant p(cfg);
    const dds_entity_t r = p.reader(topic);
    const dds_entity_t ws = dds_create_waitset(p.handle());
    dds_waitset_attach(ws, dds_create_readcondition(r, DDS_ANY_STATE), r);
    double idle_since = now_s();
    while (now_s() - idle_since < 3.0 && static_cast<long>(got.size()) < o.count) {
      dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(100));
      int n = 0;
      if (echogram)
        n = b::take_each<echotwin_bus_EchogramLine>(r, [&](const echotwin_bus_EchogramLine& l, const dds_sample_info_t&) {
          got.emplace_back(static_cast<long>(l.ping_number), now_s());
        });
      else
        n = b::take_each<echotwin_bus_Sounding>(r, [&](const echotwin_bus_Sounding& s, const dds_sample_info_t&) {
          got.emplace_back(static_cast<long>(s.ping_number), now_s());
        });
      if (n > 0) idle_since = now_s();
    }
  }
  int status = 0;
  waitpid(child, &status, 0);
  long sent = 0;
  while (sent < o.count && sent_at[sent] > 0) ++sent;
  return summarise(echogram ? "DDS echogram line (best-effort, keep-last 4)" : "DDS sounding (reliable, keep-last 1, TL)",
                   sent_at, sent, got);
}

// --- TCP: the daemon's NMEA fan-out -----------------------------------------------------------

Result tcp_case(const Options& o, bool echogram, double* sent_at) {
  std::fill(sent_at, sent_at + o.count, 0.0);
  int port_pipe[2];
  if (pipe(port_pipe) != 0) return {};
  const pid_t child = fork();
  if (child == 0) {
    close(port_pipe[0]);
    srv::asio::io_context io(1);
    srv::Hub hub(echotwin::core::embedded_default_scene());
    // The transport, not the daemon's slow-client policy: a queue as deep as the fixed one the
    // tables in docs/performance.md were measured with (600 buffers, dropped past it) and the
    // kernel's own send buffer, where the daemon's defaults (limits.nmea_*) keep 60 ticks and a
    // 16 KiB buffer, which flat out would discard the oldest messages.
    srv::NmeaTcpLimits limits;
    limits.queue_buffers = 600;
    limits.drop_limit = 1;
    limits.send_buffer_bytes = 0;
    srv::NmeaTcpServer server(io, srv::Endpoint{"tcp", "127.0.0.1", 0}, hub, limits);
    server.start();
    const unsigned short port = server.local_endpoint().port();
    if (write(port_pipe[1], &port, sizeof port) != sizeof port) _exit(1);
    close(port_pipe[1]);
    const double give_up = now_s() + 5.0;
    while (hub.out.nmea_clients == 0 && now_s() < give_up) io.run_for(std::chrono::milliseconds(10));
    echotwin::core::Sounding snd;
    snd.range_m = 50.0;
    const double t0 = now_s();
    for (long i = 0; i < o.count; ++i) {
      pace(t0, i, o.rate_hz);
      std::shared_ptr<const std::string> buf;
      std::size_t lines = 1;
      if (echogram) {
        // What the echogram server sends per ping: profile6_t with u16 samples.
        const auto v = echo_samples(o.samples, i);
        echotwin::protocol::ping::Profile6 p;
        p.ping_number = static_cast<std::uint32_t>(i);
        p.min_pwr_db = *std::min_element(v.begin(), v.end());
        p.max_pwr_db = *std::max_element(v.begin(), v.end());
        p.pwr_results.reserve(v.size());
        for (float x : v)
          p.pwr_results.push_back(static_cast<std::uint16_t>(std::lround(65535.0 * (x - p.min_pwr_db) / (p.max_pwr_db - p.min_pwr_db))));
        buf = std::make_shared<const std::string>(
            echotwin::protocol::ping::encode_frame(echotwin::protocol::ping::id::profile6_t, echotwin::protocol::ping::encode(p)));
      } else {
        snd.depth_below_transducer_m = 20.0 + 0.01 * static_cast<double>(i % 100);
        buf = std::make_shared<const std::string>(srv::render_depth_sentences(snd));
        lines = 2;
      }
      sent_at[i] = now_s();
      server.broadcast(buf, lines);
      io.poll();
    }
    const double end = now_s() + 2.0;
    while (now_s() < end) io.run_for(std::chrono::milliseconds(10));
    _exit(0);
  }
  close(port_pipe[1]);
  unsigned short port = 0;
  if (read(port_pipe[0], &port, sizeof port) != sizeof port) port = 0;
  close(port_pipe[0]);
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::vector<std::pair<long, double>> got;
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    timeval tv{3, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::string pending;
    char buf[65536];
    long index = 0;
    while (index < o.count) {
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      const double t = now_s();
      pending.append(buf, static_cast<std::size_t>(n));
      if (echogram) {
        // Ping-protocol frames: 'B' 'R' u16 payload length, u16 id, u8 src, u8 dst, payload, u16 checksum.
        while (pending.size() >= 10) {
          const std::size_t len = static_cast<unsigned char>(pending[2]) | (static_cast<unsigned char>(pending[3]) << 8);
          if (pending.size() < len + 10) break;
          got.emplace_back(index++, t);
          pending.erase(0, len + 10);
        }
      } else {
        std::size_t pos;
        while ((pos = pending.find("\r\n")) != std::string::npos) {
          const bool dbt = pending.compare(3, 3, "DBT") == 0;  // the second line of a sounding
          pending.erase(0, pos + 2);
          if (dbt) got.emplace_back(index++, t);
        }
      }
    }
  }
  close(fd);
  int status = 0;
  waitpid(child, &status, 0);
  long sent = 0;
  while (sent < o.count && sent_at[sent] > 0) ++sent;
  return summarise(echogram ? "TCP echogram frame (profile6_t, fan-out)" : "TCP NMEA DPT+DBT (NmeaTcpServer)", sent_at,
                   sent, got);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const double v = std::atof(argv[i + 1]);
    if (k == "--count") o.count = static_cast<long>(v);
    else if (k == "--rate-hz") o.rate_hz = v;
    else if (k == "--samples") o.samples = static_cast<std::size_t>(v);
    else if (k == "--ships") o.ships = static_cast<int>(v);
    else {
      std::fprintf(stderr, "usage: bus_load [--count N] [--rate-hz R (0 = flat out)] [--samples S] [--ships K]\n");
      return 2;
    }
  }
  if (o.count < 1 || o.ships < 1 || o.samples < 2) return 2;
  auto* sent_at = static_cast<double*>(mmap(nullptr, sizeof(double) * static_cast<std::size_t>(o.count),
                                            PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  if (sent_at == MAP_FAILED) return 1;
  std::printf("| case | rate Hz | sent | received | received/s | p50 ms | p99 ms | max ms |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  print(dds_case(o, false, sent_at), o);
  print(tcp_case(o, false, sent_at), o);
  print(dds_case(o, true, sent_at), o);
  print(tcp_case(o, true, sent_at), o);
  return 0;
}
