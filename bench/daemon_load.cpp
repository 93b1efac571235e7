// daemon_load: N ships x M clients against a real echotwind on 127.0.0.1, with gpsd relaying the
// same NMEA stream to the same number of clients side by side (issue 7, docs/performance.md
// "Daemon").
//
// The program writes a daemon config with N ships (each its own UDP input, NMEA TCP and echogram
// TCP port), starts echotwind, feeds every ship its own-ship sentences (GGA, VTG, HDT, XDR), and
// connects M NMEA TCP clients and E echogram clients per ship and W WebSocket consoles (/ws serves
// ship 0). A forked child starts gpsd instances (Debian's gpsd accepts 64 clients, so a ship's M
// clients are spread over ceil(M / per-instance) instances), each with a UDP source, and connects
// M watchers per ship (?WATCH={"enable":true,"nmea":true}); the first NMEA client of each ship
// forwards every read it gets from the daemon to that ship's gpsd instances, so gpsd relays the
// very bytes the daemon sent. The child has a descriptor table of its own (the hard limit here is
// 20000, less than 2 x 10^4 sockets).
//
// Clocks (one host, CLOCK_REALTIME everywhere):
//  - echogram and console latency: receipt minus the ping time the frame carries (Ping protocol
//    30100 `echotwin_ping_info` t_s, console ETP1 t_s). The feed sends no time fields (GGA with an
//    empty UTC field), so the daemon's input clock offset stays 0 and the ping time is the daemon's
//    system clock when the scheduler started the ping (server/pipeline.cpp begin_ping): the figure
//    includes the engine run, the hop back to the io thread, the fan-out and the socket.
//  - NMEA latency: the daemon's output timer of ship i fires at (k + phase_i) s of the system clock
//    (1 s output period; phase_i = frac(i x 0.6180339887), server/pipeline.hpp schedule_phase), so
//    receipt of a batch's DPT minus the tick instant before it is tick-to-client latency (valid
//    while it stays under 1 s; the per-client DPT count shows if a batch came late or not at all).
//  - gpsd latency: receipt at a gpsd watcher minus the time the forwarding client sent the bytes to
//    gpsd (kept per ship in memory shared with the child).
//
// "Receipt" is the kernel's receive time of the bytes at the client socket (SO_TIMESTAMPNS) for the
// TCP clients, so the program's own delay in reading 10^4 sockets is left out (it prints that too,
// for NMEA); the WebSocket consoles (Beast) use the time the message was read.
//
// CPU: utime + stime from /proc/PID/stat over the measuring window; memory: VmRSS, VmHWM.

#include <fcntl.h>
#include <signal.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <unordered_map>
#include <vector>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

namespace asio = boost::asio;
namespace beast = boost::beast;
using tcp = asio::ip::tcp;
using udp = asio::ip::udp;

namespace {

double now_s() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

struct Options {
  int ships = 100;
  int nmea_clients = 100;     // per ship
  int echogram_clients = 2;   // per ship
  int ws_consoles = 20;       // on ship 0
  double duration_s = 60;
  double warmup_s = 10;
  double input_rate_hz = 2;
  bool gpsd = true;
  int gpsd_clients_per_instance = 50;
  std::string gpsd_path = "gpsd";
  std::string echotwind;
  bool logbook = true;
  int connect_parallel = 200;
  // Capacity (docs/performance.md "Capacity"): the scene's level and samples, the CPUs the daemon
  // is pinned to, and the search.
  std::string fidelity;      // "" = the builtin scene as it is; L0..L3 or auto: a scene file saying so
  int samples = 0;           // device.samples_per_ping; 0 = the scene's (1000)
  std::string taskset;       // CPU list for taskset -c (e.g. "0"); "" = not pinned
  bool capacity = false;     // search the most ships with no deadline missed
  bool probe = false;        // one run at --ships: misses and cost, no latency report
  int max_ships = 1000;
  // What "on time" means (docs/performance.md "Capacity"): "all" = no ping or output deadline
  // missed and no degradation (the definition); "pings" = the engine's part only: no ping
  // deadline missed and every ping of the window at the asked level (an output tick held up by the
  // machine's scheduler, and a degradation that left the level alone, do not count).
  std::string criterion = "all";
};

[[noreturn]] void usage(const char* msg) {
  std::fprintf(stderr,
               "daemon_load: %s\n"
               "usage: daemon_load [--ships N] [--nmea-clients M] [--echogram-clients E] [--ws-consoles W]\n"
               "                   [--duration-s S] [--warmup-s S] [--input-rate-hz R] [--echotwind PATH]\n"
               "                   [--no-gpsd] [--gpsd PATH] [--gpsd-clients-per-instance K] [--no-logbook]\n"
               "       daemon_load --capacity|--probe [--fidelity L0|L1|L2|L3|auto] [--samples N] [--taskset CPUS] [--criterion all|pings]\n"
               "                   [--ships N (start)] [--max-ships N] [--nmea-clients M] [--echogram-clients E]\n"
               "                   [--duration-s S] [--warmup-s S]\n",
               msg);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  o.echotwind = (std::filesystem::path(argv[0]).parent_path() / "echotwind").string();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value for " + a).c_str());
      return argv[++i];
    };
    if (a == "--ships") o.ships = std::stoi(val());
    else if (a == "--nmea-clients") o.nmea_clients = std::stoi(val());
    else if (a == "--echogram-clients") o.echogram_clients = std::stoi(val());
    else if (a == "--ws-consoles") o.ws_consoles = std::stoi(val());
    else if (a == "--duration-s") o.duration_s = std::stod(val());
    else if (a == "--warmup-s") o.warmup_s = std::stod(val());
    else if (a == "--input-rate-hz") o.input_rate_hz = std::stod(val());
    else if (a == "--echotwind") o.echotwind = val();
    else if (a == "--no-gpsd") o.gpsd = false;
    else if (a == "--gpsd") o.gpsd_path = val();
    else if (a == "--gpsd-clients-per-instance") o.gpsd_clients_per_instance = std::stoi(val());
    else if (a == "--no-logbook") o.logbook = false;
    else if (a == "--fidelity") o.fidelity = val();
    else if (a == "--samples") o.samples = std::stoi(val());
    else if (a == "--taskset") o.taskset = val();
    else if (a == "--capacity") o.capacity = true;
    else if (a == "--probe") o.probe = true;
    else if (a == "--max-ships") o.max_ships = std::stoi(val());
    else if (a == "--criterion") o.criterion = val();
    else if (a == "--help" || a == "-h") usage("N ships x M clients against echotwind, gpsd side by side");
    else usage(("unknown option " + a).c_str());
  }
  if (o.ships < 1 || o.ships > 1000) usage("--ships: 1..1000");
  if (o.nmea_clients < 1 || o.echogram_clients < 0 || o.ws_consoles < 0) usage("client counts");
  if (!o.fidelity.empty() && o.fidelity != "L0" && o.fidelity != "L1" && o.fidelity != "L2" && o.fidelity != "L3" &&
      o.fidelity != "auto")
    usage("--fidelity: L0, L1, L2, L3 or auto");
  if (o.samples != 0 && (o.samples < 16 || o.samples > 20000)) usage("--samples: 16..20000 (docs/scene.md)");
  if (o.max_ships < 1 || o.max_ships > 1000) usage("--max-ships: 1..1000");
  if (o.criterion != "all" && o.criterion != "pings") usage("--criterion: all or pings");
  if (o.gpsd_clients_per_instance < 1 || o.gpsd_clients_per_instance > 64) usage("--gpsd-clients-per-instance: 1..64");
  return o;
}

// ---- measurement helpers ---------------------------------------------------------------------

struct Latency {
  std::vector<float> ms;
  std::vector<std::uint64_t> keys;  // which burst each sample belongs to (add_keyed), or empty
  void add(double s) { ms.push_back(static_cast<float>(s * 1e3)); }
  void add_keyed(double s, std::uint64_t key) {
    add(s);
    keys.push_back(key);
  }
  /// Splits keyed samples in two: each burst's first receipt (when its writing began: the wake-up
  /// and the queue before it) and every receipt's place after it (the burst's own length).
  void split(Latency& first, Latency& after) const {
    if (keys.size() != ms.size()) return;
    std::unordered_map<std::uint64_t, float> lo;
    for (std::size_t i = 0; i < ms.size(); ++i) {
      auto [it, fresh] = lo.try_emplace(keys[i], ms[i]);
      if (!fresh) it->second = std::min(it->second, ms[i]);
    }
    for (const auto& [k, v] : lo) first.ms.push_back(v);
    for (std::size_t i = 0; i < ms.size(); ++i) after.ms.push_back(ms[i] - lo[keys[i]]);
  }
  double pct(double p) const {
    if (ms.empty()) return NAN;
    auto k = static_cast<std::size_t>(std::min<double>(ms.size() - 1, std::floor(p * (ms.size() - 1) + 0.5)));
    auto v = ms;  // a copy: the samples keep their order (and their keys)
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
  }
  double max() const { return ms.empty() ? NAN : *std::max_element(ms.begin(), ms.end()); }
};

/// utime + stime of a process (s), or -1 when it is gone.
double cpu_s(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto p = s.rfind(')');
  if (p == std::string::npos) return -1;
  std::istringstream in(s.substr(p + 2));
  std::vector<std::string> t;
  for (std::string w; in >> w;) t.push_back(w);
  if (t.size() < 13) return -1;
  return (std::stod(t[11]) + std::stod(t[12])) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

/// Time the process's threads spent runnable but waiting for a CPU (s), summed over its threads
/// (/proc/PID/task/*/schedstat, second field, ns): how much the machine, not the program, held it.
double runqueue_wait_s(pid_t pid) {
  double ns = 0;
  std::error_code ec;
  for (const auto& t : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream f(t.path() / "schedstat");
    double run = 0, wait = 0;
    if (f >> run >> wait) ns += wait;
  }
  return ns * 1e-9;
}

/// A line of /proc/PID/status in kB (VmRSS, VmHWM), or -1.
long status_kb(pid_t pid, const std::string& key) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string l; std::getline(f, l);)
    if (l.rfind(key + ":", 0) == 0) return std::stol(l.substr(key.size() + 1));
  return -1;
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::set<unsigned short> used_ports;
unsigned short free_port() {
  // A port free for both TCP and UDP (the daemon binds both kinds), below the kernel's ephemeral
  // range (/proc/sys/net/ipv4/ip_local_port_range, 32768-60999 by default): a port taken from that
  // range and given back may be handed to any program's next outgoing socket (the daemon's own
  // among them) before the daemon binds it, which at a thousand ships happened on every start.
  static std::mt19937 pick(static_cast<unsigned>(std::random_device{}()));
  std::uniform_int_distribution<int> in_range(10000, 32767);
  for (;;) {
    const auto port = static_cast<unsigned short>(in_range(pick));
    if (used_ports.count(port)) continue;
    asio::io_context io;
    boost::system::error_code ec;
    tcp::acceptor a(io);
    a.open(tcp::v4(), ec);
    if (!ec) a.bind(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port), ec);
    if (ec) continue;
    a.close();
    udp::socket u(io);
    u.open(udp::v4(), ec);
    if (!ec) u.bind(udp::endpoint(asio::ip::make_address("127.0.0.1"), port), ec);
    if (!ec && used_ports.insert(port).second) return port;
  }
}

std::string http_get(unsigned short port, const std::string& target) {
  asio::io_context io;
  tcp::socket s(io);
  s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  // A daemon that stops answering must not hang the run: give up after 20 s.
  timeval tv{20, 0};
  setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const std::string req = "GET " + target + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  asio::write(s, asio::buffer(req));
  std::string out;
  boost::system::error_code ec;
  asio::read(s, asio::dynamic_buffer(out), ec);
  const auto p = out.find("\r\n\r\n");
  if (out.rfind("HTTP/1.1 200", 0) != 0 && out.rfind("HTTP/1.0 200", 0) != 0) throw std::runtime_error("GET " + target + ": " + out.substr(0, 40));
  return p == std::string::npos ? std::string() : out.substr(p + 4);
}

std::map<std::string, double> metrics(unsigned short port, int ship) {
  std::map<std::string, double> m;
  std::istringstream in(http_get(port, "/metrics?ship=" + std::to_string(ship)));
  for (std::string l; std::getline(in, l);) {
    if (l.empty() || l[0] == '#') continue;
    const auto sp = l.rfind(' ');
    if (sp == std::string::npos) continue;
    m[l.substr(0, sp)] = std::stod(l.substr(sp + 1));
  }
  return m;
}

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    // Close everything else the parent holds (sockets of the bench must not leak into daemons).
    for (int f = 3; f < 1024; ++f) close(f);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::perror("exec");
    _exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  if (pid <= 0) return;
  kill(pid, SIGTERM);
  for (int i = 0; i < 100; ++i) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
}

std::string nmea(const std::string& body) {
  unsigned char c = 0;
  for (char ch : body) c ^= static_cast<unsigned char>(ch);
  char cs[8];
  std::snprintf(cs, sizeof cs, "*%02X\r\n", c);
  return "$" + body + cs;
}

bool checksum_ok(std::string_view line) {
  if (line.size() < 4 || (line[0] != '$' && line[0] != '!')) return false;
  const auto star = line.rfind('*');
  if (star == std::string_view::npos || star + 3 > line.size()) return false;
  unsigned char c = 0;
  for (std::size_t i = 1; i < star; ++i) c ^= static_cast<unsigned char>(line[i]);
  return std::strtoul(std::string(line.substr(star + 1, 2)).c_str(), nullptr, 16) == c;
}

// Memory shared with the gpsd child: the phase and, per ship, when the forwarder last sent to gpsd.
constexpr int max_ships = 1000;
struct Shared {
  std::atomic<int> phase{0};        // 0 setting up, 1 measuring, 2 done
  std::atomic<int> child_ready{0};  // 1 all watchers connected, -1 failed
  std::atomic<double> forward_t_s[max_ships];
};

/// Keeps at most `parallel` connection attempts in flight (a burst of 10^4 SYNs would overflow the
/// listen backlogs), retrying refused ones (gpsd may still be starting).
class Connector {
 public:
  using Attempt = std::function<void(std::function<void(bool)>)>;
  Connector(asio::io_context& io, int parallel) : io_(io), parallel_(parallel) {}
  void add(Attempt a) { queue_.push_back({std::move(a), 0}); }
  void run() {
    while (in_flight_ < parallel_ && next_ < queue_.size()) launch(next_++);
  }
  std::size_t done() const { return ok_ + failed_; }
  std::size_t ok() const { return ok_; }
  std::size_t total() const { return queue_.size(); }

 private:
  void launch(std::size_t i) {
    ++in_flight_;
    attempt(i);
  }
  void attempt(std::size_t i) {
    queue_[i].first([this, i](bool ok) {
      if (!ok && ++queue_[i].second < 100) {
        auto t = std::make_shared<asio::steady_timer>(io_, std::chrono::milliseconds(100));
        t->async_wait([this, i, t](boost::system::error_code) { attempt(i); });
        return;
      }
      --in_flight_;
      ok ? ++ok_ : ++failed_;
      run();
    });
  }
  asio::io_context& io_;
  int parallel_;
  std::vector<std::pair<Attempt, int>> queue_;
  std::size_t next_ = 0;
  int in_flight_ = 0;
  std::size_t ok_ = 0, failed_ = 0;
};

std::atomic<bool> measuring{false};

/// Turns on kernel receive timestamps (SO_TIMESTAMPNS: CLOCK_REALTIME when the bytes reached the
/// client's socket), so the latency figures do not include the time this single-threaded program
/// takes to get round to a socket when 10^4 of them become readable in the same millisecond.
void stamp_receipts(tcp::socket& s) {
  int one = 1;
  setsockopt(s.native_handle(), SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
}

/// Waits for s to be readable, then reads what is there with the kernel's receive time of it.
/// done(ok, n, kernel_t_s, user_t_s); ok false on error or end of stream.
template <class Done>
void read_stamped(tcp::socket& s, void* buf, std::size_t len, Done done) {
  s.async_wait(tcp::socket::wait_read, [&s, buf, len, done = std::move(done)](boost::system::error_code ec) mutable {
    if (ec) return done(false, 0, 0.0, 0.0);
    iovec iov{buf, len};
    alignas(cmsghdr) char ctrl[CMSG_SPACE(sizeof(timespec)) * 2];
    msghdr m{};
    m.msg_iov = &iov;
    m.msg_iovlen = 1;
    m.msg_control = ctrl;
    m.msg_controllen = sizeof ctrl;
    const ssize_t n = recvmsg(s.native_handle(), &m, MSG_DONTWAIT);
    const double user = now_s();
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return read_stamped(s, buf, len, std::move(done));
    if (n <= 0) return done(false, 0, 0.0, 0.0);
    double kernel = user;
    for (cmsghdr* c = CMSG_FIRSTHDR(&m); c; c = CMSG_NXTHDR(&m, c))
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        kernel = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
      }
    done(true, static_cast<std::size_t>(n), kernel, user);
  });
}

/// Ship i's output tick phase (s) at a 1 s output period: server/pipeline.hpp schedule_phase,
/// the golden-ratio sequence frac(i x 0.6180339887) (a documented contract, restated here so the
/// load program stays a client of the daemon's sockets only).
double ship_tick_phase_s(int ship) {
  const double x = static_cast<double>(ship) * 0.6180339887498949;
  return x - std::floor(x);
}

/// A line-oriented TCP reader: the daemon's NMEA clients and the gpsd watchers.
struct LineClient : std::enable_shared_from_this<LineClient> {
  LineClient(asio::io_context& io, int ship) : socket(io), ship(ship) {}
  tcp::socket socket;
  int ship;
  std::array<char, 8192> buf{};
  std::string carry;
  std::function<void(const char*, std::size_t, double)> on_read;  // forwarder
  const std::atomic<double>* reference = nullptr;                 // gpsd: forward time; null: the ship's tick
  double tick_phase_s = 0.0;        // the ship's output tick phase (s into each second)
  Latency* latency = nullptr;       // kernel receive time
  Latency* user_latency = nullptr;  // when this program read it
  std::uint64_t sentences = 0, bad = 0, dpt_in_window = 0;
  bool open = false;

  void connect(tcp::endpoint ep, std::string hello, std::function<void(bool)> done) {
    socket.async_connect(ep, [self = shared_from_this(), hello = std::move(hello), done](boost::system::error_code ec) {
      if (ec) {
        self->socket.close();
        done(false);
        return;
      }
      self->socket.set_option(tcp::no_delay(true));
      stamp_receipts(self->socket);
      self->open = true;
      if (!hello.empty()) asio::write(self->socket, asio::buffer(hello));
      done(true);
      self->read();
    });
  }
  void read() {
    read_stamped(socket, buf.data(), buf.size(), [self = shared_from_this()](bool ok, std::size_t n, double t, double user) {
      if (!ok) {
        self->open = false;
        return;
      }
      if (self->on_read) self->on_read(self->buf.data(), n, user);
      self->lines(n, t, user);
      self->read();
    });
  }
  void lines(std::size_t n, double t, double user) {
    carry.append(buf.data(), n);
    std::size_t start = 0;
    bool first_dpt = true;
    for (;;) {
      const auto e = carry.find('\n', start);
      if (e == std::string::npos) break;
      std::string_view l(carry.data() + start, e - start);
      start = e + 1;
      if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
      if (l.empty() || l[0] == '{') continue;  // gpsd's JSON (VERSION, DEVICES, WATCH)
      ++sentences;
      if (!checksum_ok(l)) ++bad;
      if (first_dpt && l.size() >= 6 && l.substr(3, 3) == "DPT" && measuring.load(std::memory_order_relaxed)) {
        first_dpt = false;
        ++dpt_in_window;
        const double ref = reference ? reference->load() : std::floor(t - tick_phase_s) + tick_phase_s;
        if (reference)
          latency->add(t - ref);
        else  // the daemon's: keyed by ship and tick, to tell the wake-up from the burst
          latency->add_keyed(t - ref, static_cast<std::uint64_t>(ship) << 40 | static_cast<std::uint64_t>(std::llround(ref)));
        if (user_latency) user_latency->add(user - ref);
      }
    }
    carry.erase(0, start);
  }
};

// ---- gpsd side (child process) ---------------------------------------------------------------

struct GpsdInstance {
  int ship;
  unsigned short tcp_port, udp_port;
  int clients;
  pid_t pid = -1;
};

int run_gpsd_side(const Options& o, std::vector<GpsdInstance> inst, Shared* shm, int result_fd, const std::string& dir) {
  for (std::size_t i = 0; i < inst.size(); ++i)
    inst[i].pid = spawn({o.gpsd_path, "-N", "-n", "-b", "-S", std::to_string(inst[i].tcp_port),
                         "udp://127.0.0.1:" + std::to_string(inst[i].udp_port)},
                        i == 0 ? dir + "/gpsd0.log" : "/dev/null");
  asio::io_context io;
  Connector conn(io, o.connect_parallel);
  Latency lat;
  std::vector<std::shared_ptr<LineClient>> clients;
  for (const auto& g : inst)
    for (int k = 0; k < g.clients; ++k) {
      auto c = std::make_shared<LineClient>(io, g.ship);
      c->reference = &shm->forward_t_s[g.ship];
      c->latency = &lat;
      clients.push_back(c);
      const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), g.tcp_port);
      conn.add([c, ep, &io](std::function<void(bool)> done) {
        c->socket = tcp::socket(io);
        c->connect(ep, "?WATCH={\"enable\":true,\"nmea\":true}\n", done);
      });
    }
  conn.run();
  double cpu0 = 0, cpu1 = 0, t0 = 0, t1 = 0, wait0 = 0, wait1 = 0;
  auto gpsd_wait = [&] {
    double s = 0;
    for (auto& g : inst) s += runqueue_wait_s(g.pid);
    return s;
  };
  auto gpsd_cpu = [&] {
    double s = 0;
    for (auto& g : inst) s += std::max(0.0, cpu_s(g.pid));
    return s;
  };
  asio::steady_timer poll(io);
  int seen = 0;
  std::function<void()> tick = [&] {
    poll.expires_after(std::chrono::milliseconds(20));
    poll.async_wait([&](boost::system::error_code) {
      if (conn.done() == conn.total() && shm->child_ready.load() == 0) shm->child_ready = conn.ok() == conn.total() ? 1 : -1;
      const int p = shm->phase.load();
      if (p >= 1 && seen < 1) {
        seen = 1;
        cpu0 = gpsd_cpu();
        wait0 = gpsd_wait();
        t0 = now_s();
        measuring = true;
      }
      if (p >= 2) {
        std::fprintf(stderr, "daemon_load: gpsd side: window over\n");
        measuring = false;
        t1 = now_s();
        cpu1 = gpsd_cpu();
        wait1 = gpsd_wait();
        io.stop();
        return;
      }
      tick();
    });
  };
  tick();
  io.run();
  long rss = 0, hwm = 0;
  for (auto& g : inst) {
    rss += std::max(0L, status_kb(g.pid, "VmRSS"));
    hwm += std::max(0L, status_kb(g.pid, "VmHWM"));
  }
  std::size_t open = 0;
  std::uint64_t dmin = UINT64_MAX, dmax = 0, bad = 0;
  for (auto& c : clients) {
    open += c->open;
    dmin = std::min(dmin, c->dpt_in_window);
    dmax = std::max(dmax, c->dpt_in_window);
    bad += c->bad;
  }
  char out[1024];
  std::snprintf(out, sizeof out,
                "%zu %zu %zu %.6f %.6f %ld %ld %.4f %.4f %.4f %zu %llu %llu %llu %.6f\n", inst.size(), clients.size(), open,
                cpu1 - cpu0, t1 - t0, rss, hwm, lat.pct(0.5), lat.pct(0.99), lat.max(), lat.ms.size(),
                static_cast<unsigned long long>(dmin), static_cast<unsigned long long>(dmax),
                static_cast<unsigned long long>(bad), wait1 - wait0);
  [[maybe_unused]] auto w = write(result_fd, out, std::strlen(out));
  close(result_fd);
  // All at once: one by one, 200 instances at up to 50 ms each would hold up the report.
  for (auto& g : inst) kill(g.pid, SIGTERM);
  const double give_up = now_s() + 10;
  std::size_t left = inst.size();
  while (left > 0 && now_s() < give_up) {
    if (waitpid(-1, nullptr, WNOHANG) > 0) --left;
    else std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (auto& g : inst) kill(g.pid, SIGKILL);
  while (waitpid(-1, nullptr, WNOHANG) > 0) {}
  return 0;
}

// ---- daemon side -----------------------------------------------------------------------------

/// An echogram client: Ping-protocol frames, latency from `echotwin_ping_info` (30100) t_s.
struct EchoClient : std::enable_shared_from_this<EchoClient> {
  EchoClient(asio::io_context& io) : socket(io) {}
  tcp::socket socket;
  std::array<std::uint8_t, 16384> buf{};
  std::vector<std::uint8_t> data;
  Latency* latency = nullptr;
  std::uint64_t frames = 0, bad = 0, gaps = 0, pings_in_window = 0;
  std::uint32_t last_ping = 0;
  bool open = false;

  void read() {
    read_stamped(socket, buf.data(), buf.size(), [self = shared_from_this()](bool ok, std::size_t n, double t, double) {
      if (!ok) {
        self->open = false;
        return;
      }
      self->parse(n, t);
      self->read();
    });
  }
  void parse(std::size_t n, double t) {
    data.insert(data.end(), buf.begin(), buf.begin() + static_cast<long>(n));
    std::size_t p = 0;
    while (data.size() - p >= 10) {
      if (data[p] != 'B' || data[p + 1] != 'R') {
        ++p;
        ++bad;
        continue;
      }
      const std::size_t len = data[p + 2] | (data[p + 3] << 8);
      const unsigned id = data[p + 4] | (data[p + 5] << 8);
      if (data.size() - p < 10 + len) break;
      unsigned sum = 0;
      for (std::size_t i = 0; i < 8 + len; ++i) sum += data[p + i];
      const unsigned cs = data[p + 8 + len] | (data[p + 9 + len] << 8);
      if ((sum & 0xffff) != cs) {
        ++bad;
        ++p;
        continue;
      }
      ++frames;
      if (id == 30100 && len >= 16) {
        std::uint32_t ping;
        double t_s;
        std::memcpy(&ping, &data[p + 8], 4);
        std::memcpy(&t_s, &data[p + 16], 8);
        if (last_ping != 0 && ping > last_ping + 1) gaps += ping - last_ping - 1;
        last_ping = ping;
        if (measuring.load(std::memory_order_relaxed)) {
          ++pings_in_window;
          latency->add(t - t_s);
        }
      }
      p += 10 + len;
    }
    data.erase(data.begin(), data.begin() + static_cast<long>(p));
  }
};

/// A console on /ws: binary ETP1 ping frames (t_s at offset 16), JSON text messages.
struct WsClient : std::enable_shared_from_this<WsClient> {
  WsClient(asio::io_context& io) : ws(io) {}
  beast::websocket::stream<beast::tcp_stream> ws;
  beast::flat_buffer buf;
  std::string host;
  Latency* latency = nullptr;
  std::uint64_t frames = 0, texts = 0, gaps = 0, pings_in_window = 0, last_ping = 0;
  bool open = false;

  void connect(tcp::endpoint ep, std::function<void(bool)> done) {
    beast::get_lowest_layer(ws).async_connect(ep, [self = shared_from_this(), ep, done](boost::system::error_code ec) {
      if (ec) return done(false);
      self->host = "127.0.0.1:" + std::to_string(ep.port());
      self->ws.async_handshake(self->host, "/ws", [self, done](boost::system::error_code ec2) {
        if (ec2) return done(false);
        self->open = true;
        done(true);
        self->read();
      });
    });
  }
  void read() {
    ws.async_read(buf, [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
      if (ec) {
        self->open = false;
        return;
      }
      const double t = now_s();
      if (self->ws.got_binary() && self->buf.size() >= 84) {
        const auto* d = static_cast<const std::uint8_t*>(self->buf.data().data());
        if (std::memcmp(d, "ETP1", 4) == 0) {
          ++self->frames;
          std::uint64_t ping;
          double t_s;
          std::memcpy(&ping, d + 8, 8);
          std::memcpy(&t_s, d + 16, 8);
          if (self->last_ping != 0 && ping > self->last_ping + 1) self->gaps += ping - self->last_ping - 1;
          self->last_ping = ping;
          if (measuring.load(std::memory_order_relaxed)) {
            ++self->pings_in_window;
            self->latency->add(t - t_s);
          }
        }
      } else {
        ++self->texts;
      }
      self->buf.consume(self->buf.size());
      self->read();
    });
  }
};

struct ShipPorts {
  unsigned short udp_in, nmea_tcp, echo_tcp;
};

std::string config_json(const Options& o, const std::vector<ShipPorts>& ports, unsigned short http, const std::string& dir,
                        const std::string& scene = "builtin") {
  std::ostringstream j;
  j << "{\"schema\":\"echotwin.daemon/1\",\"http\":\"127.0.0.1:" << http << "\",";
  if (o.logbook) j << "\"logbook\":{\"path\":\"" << dir << "/logbook.sqlite\",\"retention_h\":12},";
  j << "\"limits\":{\"max_connections_per_address\":" << std::max(o.nmea_clients, o.echogram_clients) + 8 << "},\"ships\":[";
  for (std::size_t i = 0; i < ports.size(); ++i) {
    j << (i ? "," : "") << "{\"id\":\"ship" << i << "\",\"scene\":\"" << scene << "\",\"nmea_in\":\"udp://127.0.0.1:" << ports[i].udp_in
      << "\",\"nmea_out\":\"tcp://127.0.0.1:" << ports[i].nmea_tcp << "\",\"echogram_out\":\"tcp://127.0.0.1:"
      << ports[i].echo_tcp << "\"}";
  }
  j << "]}\n";
  return j.str();
}

/// Ship i's own-ship datagram: position (GGA without a UTC field: no input time, see the top),
/// VTG, HDT, XDR roll/pitch. Ships sit on a 10 x 10 grid of 100 m cells in the builtin world's
/// deep water, each swinging its heading and rolling slowly.
std::string own_ship(int i, double t) {
  const double lat = 50.10 + 0.0009 * (i % 10), lon = -10.10 - 0.0014 * ((i / 10) % 10);
  auto dm = [](double v, int deg_digits, char pos, char neg) {
    const double a = std::fabs(v);
    const int d = static_cast<int>(a);
    char b[32];
    std::snprintf(b, sizeof b, "%0*d%08.5f,%c", deg_digits, d, (a - d) * 60.0, v >= 0 ? pos : neg);
    return std::string(b);
  };
  char b[160];
  std::string out = nmea("GPGGA,," + dm(lat, 2, 'N', 'S') + "," + dm(lon, 3, 'E', 'W') + ",1,10,0.9,0.0,M,50.0,M,,");
  std::snprintf(b, sizeof b, "GPVTG,%.1f,T,,M,0.0,N,0.0,K,A", std::fmod(90.0 + i, 360.0));
  out += nmea(b);
  std::snprintf(b, sizeof b, "HEHDT,%.1f,T", std::fmod(90.0 + i + 5.0 * std::sin(t / 20.0), 360.0));
  out += nmea(b);
  std::snprintf(b, sizeof b, "YXXDR,A,%.1f,D,ROLL,A,%.1f,D,PITCH", 3.0 * std::sin(t / 4.0), 1.0 * std::sin(t / 6.0));
  out += nmea(b);
  return out;
}


// ---- the load: the own-ship feed and the clients, one for both modes ------------------------

/// What the clients of a run record. Latency sinks may be null (the capacity probe reads every
/// byte but times nothing). `echo_ping_info`: the echogram clients take kernel receive times and
/// ask for 30100 (continuous_start), which the port sends only on request; the latency run needs
/// its t_s, the capacity probe does not ask (so the daemon writes the frames and nothing more, as
/// its figures were measured). `forwarder(ship)`: the read hook of a ship's first NMEA client (the
/// gpsd side), or an empty function.
struct ClientWiring {
  Latency* nmea = nullptr;
  Latency* nmea_user = nullptr;
  Latency* echo = nullptr;
  bool echo_ping_info = false;
  std::function<std::function<void(const char*, std::size_t, double)>(int ship)> forwarder;
};

/// Every ship fed its own-ship sentences at --input-rate-hz and M NMEA + E echogram clients per
/// ship, all on one io_context run by one thread of this program.
class Fleet {
 public:
  Fleet(const Options& o, const std::vector<ShipPorts>& ports, ClientWiring w)
      : guard_(asio::make_work_guard(io)), conn(io, o.connect_parallel), o_(o), ports_(ports), w_(std::move(w)),
        feed_(io, udp::endpoint(udp::v4(), 0)), feed_timer_(io, std::chrono::steady_clock::now()) {
    if (!w_.nmea) w_.nmea = &unused_;
    if (!w_.echo) w_.echo = &unused_;
    add_ship_clients();
  }
  ~Fleet() { stop(); }

  /// The feed's first tick and the connections (with whatever was added to `conn` meanwhile), on
  /// this program's io thread.
  void start() {
    feed_tick();
    asio::post(io, [this] { conn.run(); });
    io_thread_ = std::thread([this] { io.run(); });
  }
  /// Waits (up to 120 s) until every connection attempt is over and `also_ready()` holds; returns
  /// how many connected.
  std::size_t wait_connected(const std::function<bool()>& also_ready = [] { return true; }) {
    std::size_t ok = 0;
    for (int i = 0; i < 1200; ++i) {
      std::promise<bool> p;
      asio::post(io, [&] {
        ok = conn.ok();
        p.set_value(conn.done() == conn.total());
      });
      if (p.get_future().get() && also_ready()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return ok;
  }
  void stop() {
    guard_.reset();
    io.stop();
    if (io_thread_.joinable()) io_thread_.join();
  }

  asio::io_context io;

 private:
  asio::executor_work_guard<asio::io_context::executor_type> guard_;

 public:
  Connector conn;
  std::uint64_t feed_datagrams = 0;
  std::vector<std::shared_ptr<LineClient>> nmea_clients;
  std::vector<std::shared_ptr<EchoClient>> echo_clients;

 private:
  void feed_tick() {
    const double t = now_s();
    const auto lo = asio::ip::make_address("127.0.0.1");
    for (std::size_t i = 0; i < ports_.size(); ++i) {
      boost::system::error_code ec;
      feed_.send_to(asio::buffer(own_ship(static_cast<int>(i), t)), udp::endpoint(lo, ports_[i].udp_in), 0, ec);
      ++feed_datagrams;
    }
    // On a fixed schedule, so a late tick does not slow the feed down.
    feed_timer_.expires_at(feed_timer_.expiry() + std::chrono::microseconds(static_cast<long>(1e6 / o_.input_rate_hz)));
    feed_timer_.async_wait([this](boost::system::error_code ec) {
      if (!ec) feed_tick();
    });
  }

  void add_ship_clients() {
    const auto lo = asio::ip::make_address("127.0.0.1");
    for (std::size_t s = 0; s < ports_.size(); ++s) {
      const int ship = static_cast<int>(s);
      const tcp::endpoint ep(lo, ports_[s].nmea_tcp);
      for (int k = 0; k < o_.nmea_clients; ++k) {
        auto c = std::make_shared<LineClient>(io, ship);
        c->latency = w_.nmea;
        c->user_latency = w_.nmea_user;
        c->tick_phase_s = ship_tick_phase_s(ship);
        if (k == 0 && w_.forwarder) c->on_read = w_.forwarder(ship);
        nmea_clients.push_back(c);
        conn.add([c, ep, this](std::function<void(bool)> done) {
          c->socket = tcp::socket(io);
          c->connect(ep, "", done);
        });
      }
      const tcp::endpoint eep(lo, ports_[s].echo_tcp);
      for (int k = 0; k < o_.echogram_clients; ++k) {
        auto c = std::make_shared<EchoClient>(io);
        c->latency = w_.echo;
        echo_clients.push_back(c);
        conn.add([c, eep, this, info = w_.echo_ping_info](std::function<void(bool)> done) {
          c->socket = tcp::socket(io);
          c->socket.async_connect(eep, [c, done, info](boost::system::error_code ec) {
            if (ec) {
              c->socket.close();
              return done(false);
            }
            if (info) {
              stamp_receipts(c->socket);
              // The port sends our 30100 only to a client that asks (docs/protocol.md): continuous_start.
              static const std::string ask_info = [] {
                std::string f = {'B', 'R', 2, 0, 0x78, 0x05, 0, 1, static_cast<char>(0x94), 0x75};  // 1400, u16 30100
                unsigned sum = 0;
                for (unsigned char ch : f) sum += ch;
                return f + std::string{static_cast<char>(sum & 0xff), static_cast<char>((sum >> 8) & 0xff)};
              }();
              boost::system::error_code wec;
              asio::write(c->socket, asio::buffer(ask_info), wec);
            }
            c->open = true;
            done(true);
            c->read();
          });
        });
      }
    }
  }

  const Options& o_;
  std::vector<ShipPorts> ports_;
  ClientWiring w_;
  Latency unused_;
  udp::socket feed_;
  asio::steady_timer feed_timer_;
  std::thread io_thread_;
};


// ---- capacity (docs/performance.md "Capacity") -----------------------------------------------

/// Every sample of the fleet's /metrics summed by family (the ship label and any other dropped),
/// and by family plus labels without the ship label for the pings by level.
std::map<std::string, double> fleet_metrics(unsigned short port) {
  std::map<std::string, double> m;
  std::istringstream in(http_get(port, "/metrics"));
  for (std::string l; std::getline(in, l);) {
    if (l.empty() || l[0] == '#') continue;
    const auto sp = l.rfind(' ');
    if (sp == std::string::npos) continue;
    const auto brace = l.find('{');
    const std::string family = l.substr(0, std::min(sp, brace));
    const double v = std::stod(l.substr(sp + 1));
    m[family] += v;
    if (family == "echotwin_pings_by_level_total") {
      const auto lv = l.find("level=\"");
      if (lv != std::string::npos) m[family + ":" + l.substr(lv + 7, l.find('"', lv + 7) - lv - 7)] += v;
    }
    // The latest output tick of any ship (a gauge since the daemon started): max, not a sum.
    if (family == "echotwin_output_late_seconds" && l.find("which=\"max\"") != std::string::npos)
      m["output_late_max_s"] = std::max(m["output_late_max_s"], v);
  }
  return m;
}

struct Probe {
  int ships = 0;
  bool up = false;
  double window_s = 0, cpu_s = 0, wait_s = 0;
  double ping_misses = 0, output_misses = 0, degradations = 0, pings = 0, output_ticks = 0, step = 0;
  double late_max_before_s = 0, late_max_after_s = 0;  // the latest output tick of any ship since start
  std::map<std::string, double> by_level;
  std::string criterion = "all", level;  // level: the asked one ("" = the scene's, "auto")
  bool ok() const {
    if (!up || pings <= 0 || ping_misses > 0) return false;
    if (criterion == "all") return output_misses == 0 && degradations == 0;
    return level.empty() || level == "auto" || (by_level.size() == 1 && by_level.count(level) == 1);
  }
};

/// One daemon with `ships` ships (the scene of --fidelity / --samples, pinned by --taskset), its
/// own-ship feed and M NMEA + E echogram clients per ship, measured over --duration-s after the
/// warm-up: the deadline misses and degradations of every ship, and the daemon's CPU.
Probe probe_ships(const Options& o, int ships) {
  Probe r;
  r.ships = ships;
  r.criterion = o.criterion;
  r.level = o.fidelity;
  char tmpl[] = "/tmp/daemon_load.XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  std::string scene = "builtin";
  if (!o.fidelity.empty() || o.samples > 0) {
    // The builtin world and the 50 m range of the latency runs, at the level and samples asked for.
    scene = dir + "/scene.json";
    std::ofstream f(scene);
    f << "{\"schema\":\"echotwin.scene/1\",\"name\":\"capacity\",\"charts\":[{\"kind\":\"builtin\"}],\"device\":{\"range_m\":50";
    if (o.samples > 0) f << ",\"samples_per_ping\":" << o.samples;
    f << "}";
    if (!o.fidelity.empty()) f << ",\"fidelity\":\"" << o.fidelity << "\"";
    f << "}\n";
  }
  std::vector<ShipPorts> ports(static_cast<std::size_t>(ships));
  used_ports.clear();
  for (auto& p : ports) p = {free_port(), free_port(), free_port()};
  const unsigned short http = free_port();
  {
    std::ofstream f(dir + "/daemon.json");
    f << config_json(o, ports, http, dir, scene);
  }
  std::vector<std::string> cmd;
  if (!o.taskset.empty()) cmd = {"taskset", "-c", o.taskset};
  for (const auto& a : {o.echotwind, std::string("--config"), dir + "/daemon.json", std::string("--log-level"), std::string("warn")})
    cmd.push_back(a);
  const pid_t daemon = spawn(cmd, dir + "/echotwind.log");  // taskset execs the daemon: the same pid
  bool exited = false;
  for (int i = 0; i < 2400 && !r.up && !exited; ++i) {
    try {
      http_get(http, "/api/state");
      r.up = true;
    } catch (const std::exception&) {
      // A daemon that exited (a port taken by another program between free_port and its bind) is
      // not waited for.
      exited = waitpid(daemon, nullptr, WNOHANG) == daemon;
      if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  if (!r.up) {
    std::fprintf(stderr, "daemon_load: echotwind did not come up with %d ships (log: %s/echotwind.log)\n", ships, dir.c_str());
    if (!exited) stop(daemon);
    return r;
  }
  Fleet fleet(o, ports, ClientWiring{});
  fleet.start();
  fleet.wait_connected();
  std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup_s));
  std::map<std::string, double> m0, m1;
  try {
    m0 = fleet_metrics(http);
    const double cpu0 = cpu_s(daemon), wait0 = runqueue_wait_s(daemon), t0 = now_s();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
    r.cpu_s = cpu_s(daemon) - cpu0;
    r.wait_s = runqueue_wait_s(daemon) - wait0;
    r.window_s = now_s() - t0;
    m1 = fleet_metrics(http);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "daemon_load: /metrics: %s (log: %s/echotwind.log)\n", e.what(), dir.c_str());
    r.up = false;
  }
  fleet.stop();
  stop(daemon);
  auto d = [&](const std::string& k) { return m1[k] - m0[k]; };
  r.ping_misses = d("echotwin_ping_deadline_misses_total");
  r.output_misses = d("echotwin_output_deadline_misses_total");
  r.degradations = d("echotwin_degradations_total");
  r.pings = d("echotwin_pings_total");
  r.output_ticks = d("echotwin_output_ticks_total");
  r.step = m1["echotwin_degrade_step"] / ships;
  r.late_max_before_s = m0["output_late_max_s"];
  r.late_max_after_s = m1["output_late_max_s"];  // the daemon's step, one gauge per ship
  for (const auto& [k, v] : m1)
    if (k.rfind("echotwin_pings_by_level_total:", 0) == 0 && v - m0[k] > 0) r.by_level[k.substr(30)] = v - m0[k];
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return r;
}

/// probe_ships, again with fresh ports (up to three tries) when the daemon did not come up: on a
/// machine where other programs take ports, one may go between free_port and the daemon's bind.
Probe probe_ships_retrying(const Options& o, int ships) {
  Probe r;
  for (int attempt = 0; attempt < 3 && !r.up; ++attempt) r = probe_ships(o, ships);
  return r;
}

void print_probe(const Options& o, const Probe& r) {
  std::string levels;
  for (const auto& [k, v] : r.by_level) levels += (levels.empty() ? "" : " ") + k + "=" + std::to_string(static_cast<long>(v));
  const double per_ship_ms = r.window_s > 0 ? 1e3 * r.cpu_s / r.window_s / r.ships : NAN;
  const double per_ping_us = r.pings > 0 ? 1e6 * r.cpu_s / r.pings : NAN;
  // The gauge is the worst since the daemon started: it is the window's when it rose in the window.
  char late[64];
  if (r.late_max_after_s > r.late_max_before_s)
    std::snprintf(late, sizeof late, "%.1f", 1e3 * r.late_max_after_s);
  else
    std::snprintf(late, sizeof late, "<= %.1f", 1e3 * r.late_max_after_s);
  std::printf("probe: ships %d fidelity %s samples %d clients %d+%d taskset %s: %s; ping misses %.0f, output misses %.0f, "
              "degradations %.0f (step %.0f); pings %.0f (%.1f/s; %s), output ticks %.0f (worst %s ms late); daemon cpu %.2f s = %.1f %% of a "
              "core (%.3f ms/s per ship, %.1f us per ping all in), waited %.2f s for a CPU; load %s\n",
              r.ships, o.fidelity.empty() ? "scene" : o.fidelity.c_str(), o.samples, o.nmea_clients, o.echogram_clients,
              o.taskset.empty() ? "-" : o.taskset.c_str(), !r.up ? "DID NOT RUN" : r.ok() ? "on time" : "MISSED", r.ping_misses,
              r.output_misses, r.degradations, r.step, r.pings, r.window_s > 0 ? r.pings / r.window_s : 0.0, levels.c_str(),
              r.output_ticks, late, r.cpu_s, r.window_s > 0 ? 100 * r.cpu_s / r.window_s : 0.0, per_ship_ms, per_ping_us,
              r.wait_s, loadavg().c_str());
  std::fflush(stdout);
}

/// The most ships with no deadline missed: doubling from --ships until a run misses, then halving
/// the interval between the last good and the first bad count down to an eighth of the good one.
int run_capacity(const Options& o) {
  std::printf("daemon_load: capacity, fidelity %s, samples %d, %d NMEA + %d echogram clients per ship, taskset %s, %.0f s windows after %.0f s, criterion %s\n",
              o.fidelity.empty() ? "scene" : o.fidelity.c_str(), o.samples, o.nmea_clients, o.echogram_clients,
              o.taskset.empty() ? "-" : o.taskset.c_str(), o.duration_s, o.warmup_s, o.criterion.c_str());
  std::printf("load average at start: %s\n", loadavg().c_str());
  if (o.probe) {
    const auto r = probe_ships_retrying(o, o.ships);
    print_probe(o, r);
    return r.up ? 0 : 1;
  }
  int good = 0, bad = 0;
  for (int n = o.ships; n <= o.max_ships;) {
    const auto r = probe_ships_retrying(o, n);
    print_probe(o, r);
    if (!r.up) return 1;
    if (!r.ok()) {
      bad = n;
      break;
    }
    good = n;
    if (n == o.max_ships) break;
    n = std::min(o.max_ships, 2 * n);
  }
  while (bad > 0 && bad - good > std::max(1, good / 8)) {
    const int n = (good + bad) / 2;
    const auto r = probe_ships_retrying(o, n);
    print_probe(o, r);
    if (!r.up) return 1;
    (r.ok() ? good : bad) = n;
  }
  std::printf("capacity: %d ships on time%s (first miss at %s); load average at end: %s\n", good,
              good == o.max_ships ? " (the most tried)" : "", bad > 0 ? std::to_string(bad).c_str() : "none", loadavg().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  rlimit rl{};
  getrlimit(RLIMIT_NOFILE, &rl);
  rl.rlim_cur = rl.rlim_max;
  setrlimit(RLIMIT_NOFILE, &rl);
  if (o.capacity || o.probe) return run_capacity(o);
  const std::size_t need = static_cast<std::size_t>(o.ships) * (o.nmea_clients + o.echogram_clients) + o.ws_consoles + 64;
  if (need > rl.rlim_cur) {
    std::fprintf(stderr, "daemon_load: %zu sockets needed, the descriptor limit is %llu\n", need,
                 static_cast<unsigned long long>(rl.rlim_cur));
    return 2;
  }

  char tmpl[] = "/tmp/daemon_load.XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  std::vector<ShipPorts> ports(static_cast<std::size_t>(o.ships));
  for (auto& p : ports) p = {free_port(), free_port(), free_port()};
  const unsigned short http = free_port();
  std::vector<GpsdInstance> gpsd;
  std::vector<std::vector<unsigned short>> gpsd_udp(ports.size());
  if (o.gpsd) {
    const int per_ship = (o.nmea_clients + o.gpsd_clients_per_instance - 1) / o.gpsd_clients_per_instance;
    for (int s = 0; s < o.ships; ++s)
      for (int k = 0; k < per_ship; ++k) {
        const int n = o.nmea_clients / per_ship + (k < o.nmea_clients % per_ship ? 1 : 0);
        gpsd.push_back({s, free_port(), free_port(), n});
        gpsd_udp[static_cast<std::size_t>(s)].push_back(gpsd.back().udp_port);
      }
  }

  auto* shm = static_cast<Shared*>(mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  new (shm) Shared();
  int result_pipe[2] = {-1, -1};
  pid_t child = -1;
  if (o.gpsd) {
    if (pipe(result_pipe) != 0) return 1;
    child = fork();
    if (child == 0) {
      close(result_pipe[0]);
      _exit(run_gpsd_side(o, gpsd, shm, result_pipe[1], dir));
    }
    close(result_pipe[1]);
  }

  {
    std::ofstream f(dir + "/daemon.json");
    f << config_json(o, ports, http, dir);
  }
  const pid_t daemon = spawn({o.echotwind, "--config", dir + "/daemon.json", "--log-level", "warn"}, dir + "/echotwind.log");
  bool up = false;
  for (int i = 0; i < 600 && !up; ++i) {
    try {
      http_get(http, "/api/state");
      up = true;
    } catch (const std::exception&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  if (!up) {
    std::fprintf(stderr, "daemon_load: echotwind did not come up (log: %s/echotwind.log)\n", dir.c_str());
    stop(daemon);
    if (child > 0) {
      shm->phase = 2;
      waitpid(child, nullptr, 0);
    }
    return 1;
  }
  std::printf("daemon_load: %d ships x (%d NMEA + %d echogram clients), %d consoles on ship 0, gpsd %s; %s\n", o.ships,
              o.nmea_clients, o.echogram_clients, o.ws_consoles, o.gpsd ? "side by side" : "off", dir.c_str());
  std::printf("load average at start: %s\n", loadavg().c_str());
  std::fflush(stdout);

  const auto lo = asio::ip::make_address("127.0.0.1");
  // The gpsd forwarder's socket: synchronous sends only, so its io_context never runs.
  asio::io_context forward_io;
  udp::socket forward(forward_io, udp::endpoint(udp::v4(), 0));
  Latency nmea_lat, nmea_user_lat, echo_lat, ws_lat;
  ClientWiring wiring{&nmea_lat, &nmea_user_lat, &echo_lat, true, nullptr};
  if (o.gpsd)
    wiring.forwarder = [&](int s) {
      return [&, s](const char* d, std::size_t n, double t) {
        shm->forward_t_s[s].store(t);
        for (auto port : gpsd_udp[static_cast<std::size_t>(s)]) {
          boost::system::error_code ec;
          forward.send_to(asio::buffer(d, n), udp::endpoint(lo, port), 0, ec);
        }
      };
    };
  Fleet fleet(o, ports, wiring);
  auto& io = fleet.io;
  auto& conn = fleet.conn;
  const auto& nmea_clients = fleet.nmea_clients;
  const auto& echo_clients = fleet.echo_clients;
  std::vector<std::shared_ptr<WsClient>> ws_clients;
  for (int k = 0; k < o.ws_consoles; ++k) {
    auto c = std::make_shared<WsClient>(io);
    c->latency = &ws_lat;
    ws_clients.push_back(c);
    conn.add([c, ep = tcp::endpoint(lo, http)](std::function<void(bool)> done) { c->connect(ep, done); });
  }
  const double t_connect = now_s();
  fleet.start();

  // Everyone connected (and the gpsd side), then the warm-up, then the window.
  const std::size_t connected = fleet.wait_connected([&] { return !o.gpsd || shm->child_ready.load() != 0; });
  std::printf("connected: %zu of %zu daemon clients in %.1f s; gpsd side %s\n", connected, conn.total(), now_s() - t_connect,
              !o.gpsd ? "off" : shm->child_ready.load() == 1 ? "ready" : "NOT ready");
  std::fflush(stdout);
  std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup_s));

  std::vector<std::map<std::string, double>> m0, m1;
  // Whatever goes wrong from here, the daemon and the gpsd side are stopped before exiting.
  auto read_all_metrics = [&](std::vector<std::map<std::string, double>>& into) {
    try {
      for (int s = 0; s < o.ships; ++s) into.push_back(metrics(http, s));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "daemon_load: /metrics: %s (log: %s/echotwind.log)\n", e.what(), dir.c_str());
      shm->phase = 2;
      fleet.stop();
      stop(daemon);
      if (child > 0) {
        for (int i = 0; i < 300 && waitpid(child, nullptr, WNOHANG) != child; ++i)
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      std::exit(1);
    }
  };
  std::fprintf(stderr, "daemon_load: reading /metrics of %d ships\n", o.ships);
  read_all_metrics(m0);
  std::fprintf(stderr, "daemon_load: measuring for %.0f s\n", o.duration_s);
  const long rss0 = status_kb(daemon, "VmRSS");
  const double cpu0 = cpu_s(daemon), self0 = cpu_s(getpid()), wait0 = runqueue_wait_s(daemon), t0 = now_s();
  measuring = true;
  shm->phase = 1;
  std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
  measuring = false;
  shm->phase = 2;
  const double cpu1 = cpu_s(daemon), self1 = cpu_s(getpid()), wait1 = runqueue_wait_s(daemon), t1 = now_s();
  const long rss1 = status_kb(daemon, "VmRSS"), hwm1 = status_kb(daemon, "VmHWM");
  std::fprintf(stderr, "daemon_load: window over, reading /metrics\n");
  read_all_metrics(m1);
  const std::string load_end = loadavg();
  std::fprintf(stderr, "daemon_load: waiting for the gpsd side\n");

  std::string child_line;
  if (o.gpsd) {
    char b[1024];
    pollfd pf{result_pipe[0], POLLIN, 0};
    if (poll(&pf, 1, 60000) == 1) {
      const auto n = read(result_pipe[0], b, sizeof b - 1);
      if (n > 0) child_line.assign(b, static_cast<std::size_t>(n));
    }
  }
  fleet.stop();
  stop(daemon);
  if (child > 0) {
    // The child stops its gpsd instances itself (bounded at 10 s); SIGKILL only if it hangs.
    std::fprintf(stderr, "daemon_load: waiting for the gpsd side to stop its instances\n");
    bool gone = false;
    for (int i = 0; i < 300 && !gone; ++i) {
      gone = waitpid(child, nullptr, WNOHANG) == child;
      if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (!gone) stop(child);
  }

  // ---- report ----
  const double window = t1 - t0;
  auto delta = [&](const std::string& k) {
    double d = 0;
    for (std::size_t s = 0; s < m0.size(); ++s) d += m1[s][k] - m0[s][k];
    return d;
  };
  std::size_t nmea_open = 0, echo_open = 0, ws_open = 0;
  std::uint64_t dmin = UINT64_MAX, dmax = 0, nmea_bad = 0, echo_gaps = 0, echo_bad = 0, ws_gaps = 0;
  for (auto& c : nmea_clients) {
    nmea_open += c->open;
    dmin = std::min(dmin, c->dpt_in_window);
    dmax = std::max(dmax, c->dpt_in_window);
    nmea_bad += c->bad;
  }
  for (auto& c : echo_clients) {
    echo_open += c->open;
    echo_gaps += c->gaps;
    echo_bad += c->bad;
  }
  for (auto& c : ws_clients) {
    ws_open += c->open;
    ws_gaps += c->gaps;
  }
  const double dcpu = cpu1 - cpu0;
  std::printf("window: %.1f s after %.0f s warm-up; load average at end: %s\n", window, o.warmup_s, load_end.c_str());
  std::printf("daemon: cpu %.2f s = %.1f %% of one core; per ship %.3f %% of a core (%.3f ms/s); RSS %ld kB (start of window %ld kB, peak %ld kB)\n",
              dcpu, 100 * dcpu / window, 100 * dcpu / window / o.ships, 1e3 * dcpu / window / o.ships, rss1, rss0, hwm1);
  std::printf("daemon: its threads waited %.2f s for a CPU in the window (runnable, not running: the machine's load)\n", wait1 - wait0);
  std::printf("daemon: pings %.0f (%.1f/s), skipped busy %.0f, input datagrams %.0f, input rejects %.0f\n", delta("echotwin_pings_total"),
              delta("echotwin_pings_total") / window, delta("echotwin_pings_skipped_busy_total"), delta("echotwin_input_datagrams_total"),
              delta("echotwin_input_outcomes_total") - delta("echotwin_input_sentences_accepted_total"));
  std::printf("drops (/metrics, window): echogram frames %.0f, echogram clients %.0f, nmea clients %.0f, console frames %.0f, console clients %.0f, refused connections %.0f\n",
              delta("echotwin_echogram_frames_dropped_total"), delta("echotwin_echogram_clients_dropped_total"),
              delta("echotwin_nmea_clients_dropped_total"), m1[0]["echotwin_console_frames_dropped_total"] - m0[0]["echotwin_console_frames_dropped_total"],
              m1[0]["echotwin_console_clients_dropped_total"] - m0[0]["echotwin_console_clients_dropped_total"],
              delta("echotwin_connections_refused_total"));
  std::printf("nmea: %zu clients open of %zu; DPT per client in window min %llu max %llu; bad checksums %llu; latency tick->client p50 %.3f ms p99 %.3f ms max %.3f ms (%zu samples)\n",
              nmea_open, nmea_clients.size(), static_cast<unsigned long long>(dmin), static_cast<unsigned long long>(dmax),
              static_cast<unsigned long long>(nmea_bad), nmea_lat.pct(0.5), nmea_lat.pct(0.99), nmea_lat.max(), nmea_lat.ms.size());
  std::printf("nmea: latency tick->read by this program p50 %.3f ms p99 %.3f ms (the figures above are kernel receive times)\n",
              nmea_user_lat.pct(0.5), nmea_user_lat.pct(0.99));
  {
    Latency first, after;
    nmea_lat.split(first, after);
    std::printf("nmea: each tick's first receipt after the tick p50 %.3f ms p99 %.3f ms (%zu ticks); a receipt after its tick's first p50 %.3f ms p99 %.3f ms\n",
                first.pct(0.5), first.pct(0.99), first.ms.size(), after.pct(0.5), after.pct(0.99));
  }
  std::printf("echogram: %zu clients open of %zu; ping gaps %llu; bad bytes %llu; latency ping->client p50 %.3f ms p99 %.3f ms max %.3f ms (%zu samples)\n",
              echo_open, echo_clients.size(), static_cast<unsigned long long>(echo_gaps), static_cast<unsigned long long>(echo_bad),
              echo_lat.pct(0.5), echo_lat.pct(0.99), echo_lat.max(), echo_lat.ms.size());
  std::printf("console: %zu open of %zu; ping gaps %llu; latency ping->console p50 %.3f ms p99 %.3f ms max %.3f ms (%zu samples)\n", ws_open,
              ws_clients.size(), static_cast<unsigned long long>(ws_gaps), ws_lat.pct(0.5), ws_lat.pct(0.99), ws_lat.max(), ws_lat.ms.size());
  std::printf("load program itself: cpu %.2f s = %.1f %% of one core (its gpsd child not included)\n", self1 - self0, 100 * (self1 - self0) / window);
  if (o.gpsd) {
    std::size_t gi = 0, gc = 0, gopen = 0, gn = 0;
    double gcpu = 0, gw = 0, g50 = NAN, g99 = NAN, gmax = NAN;
    long grss = 0, ghwm = 0;
    unsigned long long gdmin = 0, gdmax = 0, gbad = 0;
    double gwait = 0;
    if (std::sscanf(child_line.c_str(), "%zu %zu %zu %lf %lf %ld %ld %lf %lf %lf %zu %llu %llu %llu %lf", &gi, &gc, &gopen, &gcpu, &gw, &grss,
                    &ghwm, &g50, &g99, &gmax, &gn, &gdmin, &gdmax, &gbad, &gwait) == 15) {
      std::printf("gpsd: %zu instances, %zu of %zu watchers open; cpu %.2f s = %.1f %% of one core; per ship %.3f %% of a core; RSS %ld kB (peak %ld kB)\n",
                  gi, gopen, gc, gcpu, 100 * gcpu / gw, 100 * gcpu / gw / o.ships, grss, ghwm);
      std::printf("gpsd: its processes waited %.2f s for a CPU in the window, summed over the instances\n", gwait);
      std::printf("gpsd: DPT per watcher in window min %llu max %llu; bad checksums %llu; latency forward->watcher p50 %.3f ms p99 %.3f ms max %.3f ms (%zu samples)\n",
                  gdmin, gdmax, gbad, g50, g99, gmax, gn);
      std::printf("ratio: daemon cpu / gpsd cpu = %.2f (daemon: engine pings, echogram and consoles as well; gpsd: NMEA relay only)\n",
                  (dcpu / window) / (gcpu / gw));
    } else {
      std::printf("gpsd: no result from the gpsd side ('%s')\n", child_line.c_str());
    }
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return 0;
}
