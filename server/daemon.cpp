#include "server/daemon.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <limits>
#include <thread>

#include <boost/asio/thread_pool.hpp>
#include <spdlog/spdlog.h>

#include "core/echo/engine.hpp"
#include "server/echogram.hpp"
#include "server/fanout.hpp"
#include "server/logbook.hpp"
#include "server/net.hpp"
#include "server/nmea_out.hpp"
#include "server/playback.hpp"
#include "server/service_notify.hpp"
#include "server/schedule.hpp"

namespace echotwin::server {

namespace {

/// Everything one own-ship runs: its Hub and publishers (its schedules are the Runner's).
struct Ship {
  Ship(asio::io_context&, const ShipOptions& o) : hub(o.scene), options(o) {}
  Hub hub;
  ShipOptions options;
  std::vector<std::unique_ptr<NmeaTcpServer>> nmea_tcp;
  std::vector<std::unique_ptr<NmeaUdpOutput>> nmea_udp;
  std::vector<std::unique_ptr<NmeaSerialOutput>> nmea_serial;
  std::vector<std::unique_ptr<EchogramTcpServer>> echograms;
};

/// The engine threads yield the CPU to the io thread: nice +10 over the daemon's, which Linux's
/// scheduler weighs about 10 to 1 (sched_prio_to_weight: 1024 at nice 0, 110 at nice 10). So on a
/// machine short of CPU the pings wait (and miss their deadlines, which the degradation answers)
/// while output ticks, sockets and the API do not (docs/performance.md "Deadlines under load").
/// Linux gives each thread its own nice value; once per pool thread, on its first job.
void lower_engine_thread_priority() {
  constexpr int engine_nice_increment = 10;
  thread_local bool done = false;
  if (done) return;
  done = true;
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  errno = 0;
  const int nice_now = ::getpriority(PRIO_PROCESS, tid);
  if (errno == 0) ::setpriority(PRIO_PROCESS, tid, std::min(19, nice_now + engine_nice_increment));
}

/// What a ping's echogram frames carry of the Hub besides the ping and its sounding.
struct EchogramContext {
  std::size_t ship_index = 0;
  double draft_m = 0.0, sound_speed_mps = 0.0;
  bool input_stale = false;
};

class Runner {
 public:
  Runner(asio::io_context& io, asio::thread_pool& pool, Logbook* logbook)
      : io_(io), pool_(pool), logbook_(logbook), driver_(io, scheduler_, clock_) {}

  std::vector<std::unique_ptr<Ship>> ships;
  bool degrade = true;  ///< DaemonOptions::degrade: the degradation policy's look runs

  /// The live schedules (server/schedule.hpp) on the wall clock: every ship's pings, then every
  /// ship's output ticks, the logbook, the degradation policy's look.
  void start() {
    for (auto& s : ships)
      scheduler_.add(std::make_unique<PingSchedule>(s->hub, [this, &s = *s](Hub&, double due) { ping(s, due); }));
    for (auto& s : ships)
      scheduler_.add(std::make_unique<OutputSchedule>(
          s->hub, s->options.nmea, clock_, [this, &s = *s](const NmeaBatch& b, double now) { publish(s, b, now); }));
    if (logbook_) scheduler_.add(std::make_unique<LogbookSchedule>([this](double now) { write_logbook(now); }));
    if (degrade) scheduler_.add(std::make_unique<DegradeSchedule>(*this));
    driver_.start();
  }
  void stop() {
    stopped_ = true;
    driver_.stop();
  }

 private:
  void ping(Ship& s, double due_s) {
    // The ping is the one of its scheduled instant, even when the timer fires late (a loaded
    // machine): its input is the state at that instant, so a replay of the input pings alike.
    const auto busy = s.hub.out.pings_skipped_busy;
    auto job = begin_ping(s.hub, due_s);
    // The previous ping still runs: this ping time is lost, a missed deadline.
    if (s.hub.out.pings_skipped_busy != busy) ++s.hub.demand.ping_deadline_misses;
    if (!job) return;
    // Its deadline: back from the engine by the time the next ping is due.
    const double deadline = due_s + ping_interval_s(s.hub);
    if (!job->ping_fn) {
      // The depth only (no engine: a chart look-up, microseconds): on the io thread, so a ship
      // degraded to it keeps time even when the engine threads get no CPU.
      finish(s, run_ping(std::move(*job)), deadline);
      return;
    }
    // The engine runs on the pool; the io thread only copies the job in and the result out, so
    // sockets, timers and the other ships never wait for a ping (docs/operations.md). The
    // echogram's frames leave from the engine's thread as soon as the ping is drawn and reported,
    // not after the hand-back (server/echogram.hpp): what they carry of the Hub is copied here.
    // The servers outlive every job (run_daemon joins the pool before the ships go), and one that
    // has stopped sends nothing.
    std::vector<EchogramTcpServer*> echograms;
    for (auto& e : s.echograms) echograms.push_back(e.get());
    const auto& hub = s.hub;
    const EchogramContext context{hub.ship_index, hub.scene.transducer.draft_m, hub.scene.device.sound_speed_mps,
                                  hub.input_alarm.active};
    asio::post(pool_, [this, &s, deadline, job = std::move(*job), echograms = std::move(echograms), context]() mutable {
      lower_engine_thread_priority();
      auto result = run_ping(std::move(job));
      if (!echograms.empty() && result.ping) {
        PingFrames frames(result.ping, result.sounding, context.ship_index, context.draft_m, context.sound_speed_mps,
                          context.input_stale);
        for (auto* e : echograms) e->send_ping_now(frames, result.ping.get());
      }
      asio::post(io_, [this, &s, deadline, result = std::move(result)]() mutable {
        if (stopped_) return;
        finish(s, std::move(result), deadline);
      });
    });
  }

  void finish(Ship& s, PingResult result, double deadline_s) {
    if (wall_clock_s() > deadline_s) ++s.hub.demand.ping_deadline_misses;
    finish_ping(s.hub, std::move(result));
  }

 public:
  /// One output tick's sentences to every NMEA output of the ship (live, or from a playback).
  void publish(Ship& s, const NmeaBatch& batch, double now) {
    auto buf = std::make_shared<const std::string>(batch.joined());
    std::size_t deepest = 0;
    for (auto& o : s.nmea_tcp) deepest = std::max(deepest, o->broadcast(buf, batch.sentences.size()));
    s.hub.out.nmea_queue_depth_max = deepest;
    const double unix_t = s.hub.tracker.input_time_of(now);
    for (auto& o : s.nmea_udp) o->send(batch, unix_t);
    for (auto& o : s.nmea_serial) o->send(batch);
  }

  /// Every ship's logbook row for the second at now.
  void write_logbook(double now) {
    std::vector<LogbookRow> rows;
    rows.reserve(ships.size());
    for (auto& s : ships) {
      rows.push_back(logbook_row(s->hub, now));
      ++s->hub.out.logbook_rows;
      s->hub.out.logbook_errors = logbook_->errors();
    }
    logbook_->append(std::move(rows));
  }

 private:
  // The degradation policy (server/demand.hpp DegradeStep; docs/performance.md "Deadlines under
  // load"): once a second, a step up when any ship missed a ping or output deadline since the last
  // look (at most one step per hold_s, so that the pings already running at the old step do not
  // push it further), a step down after recover_s without a miss. A step down that is followed
  // by misses within recover_s doubles recover_s (up to recover_max_s), so a load the daemon
  // cannot carry at the lower step is probed ever more rarely; a minute without misses at step 0
  // resets it.
  static constexpr double hold_s = 2.0;
  static constexpr double recover_min_s = 10.0;
  static constexpr double recover_max_s = 80.0;

  /// The policy's look, once a second of the wall clock (live only: a recording has no deadlines).
  class DegradeSchedule final : public Schedule {
   public:
    explicit DegradeSchedule(Runner& r) : runner_(r) {}
    double due_s(double) const override { return next_s_; }
    void run(double, double now_s) override {
      runner_.evaluate_degradation(now_s);
      next_s_ = now_s + 1.0;
    }
    void restart(double now_s) override { next_s_ = now_s + 1.0; }

   private:
    Runner& runner_;
    double next_s_ = 0.0;
  };

  void evaluate_degradation(double now) {
    std::uint64_t misses = 0;
    for (auto& s : ships) misses += s->hub.demand.ping_deadline_misses + s->hub.demand.output_deadline_misses;
    const bool missed = misses != misses_seen_;
    misses_seen_ = misses;
    if (!std::isfinite(quiet_since_)) quiet_since_ = now;
    int step = step_;
    if (missed) {
      if (now - last_recovery_ < recover_s_) recover_s_ = std::min(recover_max_s, 2.0 * recover_s_);
      if (step_ < degrade_step_max && now - last_change_ >= hold_s) step = step_ + 1;
      quiet_since_ = now;
    } else if (step_ > 0 && now - quiet_since_ >= recover_s_) {
      step = step_ - 1;
      quiet_since_ = now;
      last_recovery_ = now;
    } else if (step_ == 0 && now - quiet_since_ >= 60.0) {
      recover_s_ = recover_min_s;
    }
    if (step == step_) return;
    const bool up = step > step_;
    step_ = step;
    last_change_ = now;
    for (auto& s : ships) {
      s->hub.demand.degrade_step = step_;
      if (up) ++s->hub.demand.degradations;
      else ++s->hub.demand.recoveries;
    }
    if (up) spdlog::warn("deadlines missed: degradation step {} ({})", step_, degrade_step_name(step_));
    else spdlog::info("no deadline missed for {:.0f} s: degradation step {} ({})", recover_s_, step_, degrade_step_name(step_));
  }

  asio::io_context& io_;
  asio::thread_pool& pool_;
  Logbook* logbook_;
  WallClock clock_;
  Scheduler scheduler_;
  WallClockDriver driver_;
  int step_ = 0;
  std::uint64_t misses_seen_ = 0;
  double quiet_since_ = std::numeric_limits<double>::infinity();
  double last_change_ = -std::numeric_limits<double>::infinity();
  double last_recovery_ = -std::numeric_limits<double>::infinity();
  double recover_s_ = recover_min_s;
  bool stopped_ = false;
};

}  // namespace

int run_daemon(const DaemonOptions& options, const DaemonExtension& extension_fn) {
  // Before the io context and the ships: the client sessions' sockets live on the writers'
  // contexts, which must outlive them, and a session may be held by a job still queued on the io
  // context when it is destroyed (a console's hand-back), so the writers' contexts go last.
  FanoutPool fanout(options.fanout_threads);
  asio::io_context io(1);
  const unsigned hw = std::max(2u, std::thread::hardware_concurrency());
  asio::thread_pool pool(options.engine_threads > 0 ? options.engine_threads : hw - 1);

  std::unique_ptr<Logbook> logbook;
  if (!options.logbook_path.empty()) {
    try {
      // Depth output matters more than the record: a logbook that cannot be opened (disk full, a
      // path not writable) is retried while the daemon runs, and says so (issue 18 item 6).
      logbook = std::make_unique<Logbook>(options.logbook_path, options.logbook_retention_s, true);
      if (const auto h = logbook->health(); !h.open)
        spdlog::warn("{}; starting without a logbook, retried every {:.0f} s (/api/state \"logbook\")", h.last_error,
                     Logbook::reopen_interval_s);
    } catch (const LogbookError& e) {
      spdlog::error("cannot start: {}", e.what());
      return 2;
    }
  }

  // A recording as the input (--play): read whole before anything opens, so a bad file changes nothing.
  std::optional<std::vector<protocol::RecordedDatagram>> recording;
  if (!options.play.path.empty()) {
    auto loaded = load_recording(options.play.path, options.scene.inputs);
    if (!loaded) {
      spdlog::error("cannot start: --play {}", loaded.error());
      return 2;
    }
    recording = std::move(loaded).value();
  }

  Runner runner(io, pool, logbook.get());
  runner.degrade = options.degrade;
  Fleet fleet;
  std::map<std::string, std::unique_ptr<UdpInput>> inputs;
  std::vector<std::unique_ptr<HttpServer>> https;
  std::unique_ptr<Playback> playback;
  std::shared_ptr<void> extension;  // destroyed before the ships it listens to
  // The daemon clock starts now, or where the recording starts.
  const double started = recording ? recording->front().receive_t_s.value_or(0.0) : wall_clock_s();
  // One gate for every port: the global connection limit and the wrong-token back-off.
  auto gate = std::make_shared<ConnectionGate>(
      ConnectionGate::Options{options.limits.max_connections, options.limits.max_connections_per_address});
  try {
    const auto ship_options = options.ships();
    for (std::size_t i = 0; i < ship_options.size(); ++i) {
      auto ship = std::make_unique<Ship>(io, ship_options[i]);
      Hub& hub = ship->hub;
      hub.scene_label = ship_options[i].scene_label;
      hub.started_t_s = started;
      hub.ship_id = ship_options[i].id;
      hub.ship_index = i;
      hub.control_token = options.control_token;
      hub.rng.seed(options.seed + i);
      hub.ingest.set_source_filter(ship_options[i].source_ids);
      hub.logbook = logbook.get();
      hub.set_twin_config(ship_options[i].twin);
      hub.world_seed = options.seed + i;  // the ship's world: speckle fixed per footprint cell
      // The echo engine of the ship's scene (tables built once); the pool calls it concurrently
      // for different ships. `echotwin replay` sets up its ship the same way.
      hub.ping_fn = engine_ping_fn(hub);
      // The other levels its auto choice and the degradation steps may ask for, built now, not
      // on the io thread while it runs (server/demand.hpp).
      build_engines(hub);
      if (recording) spdlog::info("ship {}: nmea input  {} (playback; its UDP inputs are not opened)", hub.ship_id, options.play.path);
      for (const auto& e : ship_options[i].nmea_in) {
        if (recording) break;
        const auto key = e.address + ":" + std::to_string(e.port);
        if (auto it = inputs.find(key); it != inputs.end() && e.port != 0) {
          it->second->add_ship(hub);
          continue;
        }
        auto in = std::make_unique<UdpInput>(io, e, hub, ship_options[i].nmea_in_options);
        spdlog::info("ship {}: nmea input  udp://{}:{}", hub.ship_id, e.address, in->local_endpoint().port());
        inputs.emplace(key + (e.port == 0 ? "#" + std::to_string(inputs.size()) : ""), std::move(in));
      }
      NmeaTcpLimits nl;
      nl.queue_buffers = options.limits.nmea_queue_buffers;
      nl.drop_limit = options.limits.nmea_drop_limit;
      nl.send_buffer_bytes = options.limits.nmea_send_buffer_bytes;
      nl.max_per_address = options.limits.max_connections_per_address;
      nl.gate = gate;
      nl.fanout = &fanout;
      for (const auto& e : ship_options[i].nmea_out) {
        ship->nmea_tcp.push_back(std::make_unique<NmeaTcpServer>(io, e, hub, nl));
        spdlog::info("ship {}: nmea output tcp://{}:{}", hub.ship_id, e.address, ship->nmea_tcp.back()->local_endpoint().port());
      }
      for (const auto& e : ship_options[i].nmea_udp_out) {
        ship->nmea_udp.push_back(std::make_unique<NmeaUdpOutput>(io, e, hub));
        spdlog::info("ship {}: nmea output {}", hub.ship_id, ship->nmea_udp.back()->describe());
      }
      for (const auto& c : ship_options[i].nmea_serial_out) {
        ship->nmea_serial.push_back(std::make_unique<NmeaSerialOutput>(io, c));
        spdlog::info("ship {}: nmea output {}", hub.ship_id, ship->nmea_serial.back()->describe());
      }
      for (const auto& c : ship_options[i].iec450_out) {
        ship->nmea_udp.push_back(std::make_unique<NmeaUdpOutput>(io, c, hub));
        spdlog::info("ship {}: nmea output {}", hub.ship_id, ship->nmea_udp.back()->describe());
      }
      EchogramLimits el;
      el.queue_frames = options.limits.echogram_queue_frames;
      el.drop_limit = options.limits.echogram_drop_limit;
      el.max_per_address = options.limits.max_connections_per_address;
      el.max_request_bytes = options.limits.max_request_bytes;
      el.send_buffer_bytes = options.limits.echogram_send_buffer_bytes;
      el.gate = gate;
      el.fanout = &fanout;
      for (const auto& e : ship_options[i].echogram_out) {
        ship->echograms.push_back(std::make_unique<EchogramTcpServer>(io, e, hub, el));
        spdlog::info("ship {}: echogram    {}://{}:{}", hub.ship_id, e.scheme.empty() ? "tcp" : e.scheme, e.address,
                     ship->echograms.back()->local_endpoint().port());
      }
      fleet.push_back(&hub);
      runner.ships.push_back(std::move(ship));
    }
    for (auto* h : fleet) h->fleet = &fleet;
    if (recording) {
      std::vector<PlayerShip> players;
      for (auto& s : runner.ships) {
        PlayerShip p;
        p.hub = &s->hub;
        p.nmea = s->options.nmea;
        // As a record file names them (dst=): an IPv6 address in brackets.
        for (const auto& e : s->options.nmea_in) {
          const bool v6 = e.address.find(':') != std::string::npos;
          p.inputs.push_back("udp://" + (v6 ? "[" + e.address + "]" : e.address) + ":" + std::to_string(e.port));
        }
        for (const auto& a : s->options.nmea_in_options.allow) p.allow.push_back(resolve_address(a).to_string());
        players.push_back(std::move(p));
      }
      PlayerSinks sinks;
      sinks.nmea = [&runner](std::size_t i, double now, const NmeaBatch& b) { runner.publish(*runner.ships[i], b, now); };
      if (logbook) sinks.logbook = [&runner](double now) { runner.write_logbook(now); };
      playback = std::make_unique<Playback>(io, RecordPlayer(std::move(*recording), std::move(players), std::move(sinks)),
                                            options.play);
      for (auto* h : fleet) h->playback = playback.get();
    }
    for (const auto& e : options.http) {
      https.push_back(std::make_unique<HttpServer>(
          io, e, *fleet.front(), HttpOptions{{options.http_allowed_hosts, options.http_allowed_origins}, gate, &fanout}));
      spdlog::info("http        http://{}:{}/", e.address, https.back()->local_endpoint().port());
    }
    if (extension_fn) {
      extension = extension_fn(io, fleet);
      // The bus publishes every ship's echogram lines: an echogram consumer for the whole run.
      for (auto* h : fleet) ++h->demand.fixed_consumers;
    }
  } catch (const core::SceneError& e) {
    // A scene or chart that cannot be used (a chart file missing, a FIFO, too large): a
    // configuration error, exit 2 as every other (docs/operations.md, docs/charts.md).
    spdlog::error("cannot start: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("cannot start: {}", e.what());
    return 1;
  }

  fanout.start();
  for (auto& [k, i] : inputs) i->start();
  for (auto& s : runner.ships) {
    for (auto& o : s->nmea_tcp) o->start();
    for (auto& o : s->echograms) o->start();
  }
  for (auto& h : https) h->start();
  if (playback) playback->start();
  else runner.start();

  ServiceNotifier service(io);  // systemd's Type=notify (deploy/echotwind@.service)
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](boost::system::error_code ec, int sig) {
    if (ec) return;
    spdlog::info("stopping on signal {}", sig);
    service.stopping();
    runner.stop();
    if (playback) playback->stop();
    for (auto& [k, i] : inputs) i->stop();
    for (auto& s : runner.ships) {
      for (auto& o : s->nmea_tcp) o->stop();
      for (auto& o : s->echograms) o->stop();
    }
    for (auto& h : https) h->stop();
    // Idle HTTP keep-alive sessions would hold the loop open; their sockets close with the handlers.
    io.stop();
  });

  spdlog::info("echotwind started: {} ship(s); ship 0 scene '{}' ({}), draft {} m", fleet.size(),
               fleet.front()->scene.name, fleet.front()->scene_label, fleet.front()->scene.transducer.draft_m);
  // Every socket was bound and is listening (their constructors above): connections from now on
  // are answered, so the manager may start what depends on this daemon.
  service.ready(std::to_string(fleet.size()) + " ship(s) running");
  io.run();
  // The writers finish the job they are on; the sessions' sockets close with the ships.
  fanout.stop();
  pool.join();
  if (logbook) logbook->flush();
  const auto& h0 = *fleet.front();
  spdlog::info("echotwind stopped: ship 0: {} datagrams in, {} accepted, {} rejected, {} pings", h0.ingest.counters().datagrams,
               h0.ingest.counters().accepted, h0.ingest.counters().rejected_total(), h0.out.pings);
  return 0;
}

}  // namespace echotwin::server
