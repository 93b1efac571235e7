#include "server/daemon.hpp"

#include <spdlog/spdlog.h>

#include "server/net.hpp"

namespace echotwin::server {

namespace {

/// Fires the NMEA output on the device's interval, aligned to whole multiples of it.
class OutputTimer {
 public:
  OutputTimer(asio::io_context& io, Hub& hub, std::vector<std::unique_ptr<NmeaTcpServer>>& outs)
      : timer_(io), hub_(hub), outs_(outs) {}
  void start() { schedule(); }
  void stop() { timer_.cancel(); }

 private:
  void schedule() {
    const double period = hub_.scene.device.output_interval_s;
    const double now = wall_clock_s();
    const double next = (std::floor(now / period) + 1.0) * period;
    timer_.expires_after(std::chrono::microseconds(static_cast<long long>((next - now) * 1e6)));
    timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      tick();
      schedule();
    });
  }

  void tick() {
    const double now = wall_clock_s();
    const double t = hub_.tracker.input_time_of(now);  // ping time on the input clock (DESIGN §3)
    hub_.last_sounding = core::sound(hub_.tracker.state_at(t), hub_.chart, hub_.scene, t);
    ++hub_.out.soundings;
    auto buf = std::make_shared<const std::string>(render_depth_sentences(hub_.last_sounding));
    for (auto& o : outs_) o->broadcast(buf, 2);
  }

  asio::steady_timer timer_;
  Hub& hub_;
  std::vector<std::unique_ptr<NmeaTcpServer>>& outs_;
};

}  // namespace

int run_daemon(const DaemonOptions& options) {
  asio::io_context io(1);
  Hub hub(options.scene);
  hub.scene_label = options.scene_label;
  hub.started_t_s = wall_clock_s();

  std::vector<std::unique_ptr<UdpInput>> inputs;
  std::vector<std::unique_ptr<NmeaTcpServer>> outputs;
  std::vector<std::unique_ptr<HttpServer>> https;
  try {
    for (const auto& e : options.nmea_in) {
      inputs.push_back(std::make_unique<UdpInput>(io, e, hub, options.nmea_in_options));
      spdlog::info("nmea input  udp://{}", e.address + ":" + std::to_string(inputs.back()->local_endpoint().port()));
    }
    for (const auto& e : options.nmea_out) {
      outputs.push_back(std::make_unique<NmeaTcpServer>(io, e, hub));
      spdlog::info("nmea output tcp://{}", e.address + ":" + std::to_string(outputs.back()->local_endpoint().port()));
    }
    for (const auto& e : options.http) {
      https.push_back(std::make_unique<HttpServer>(io, e, hub));
      spdlog::info("http        http://{}/metrics /api/state",
                   e.address + ":" + std::to_string(https.back()->local_endpoint().port()));
    }
  } catch (const std::exception& e) {
    spdlog::error("cannot start: {}", e.what());
    return 1;
  }

  OutputTimer timer(io, hub, outputs);
  for (auto& i : inputs) i->start();
  for (auto& o : outputs) o->start();
  for (auto& h : https) h->start();
  timer.start();

  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](boost::system::error_code ec, int sig) {
    if (ec) return;
    spdlog::info("stopping on signal {}", sig);
    timer.stop();
    for (auto& i : inputs) i->stop();
    for (auto& o : outputs) o->stop();
    for (auto& h : https) h->stop();
    // Idle HTTP keep-alive sessions would hold the loop open; their sockets close with the handlers.
    io.stop();
  });

  spdlog::info("echotwind started: scene '{}' ({}), draft {} m", hub.scene.name, hub.scene_label,
               hub.scene.transducer.draft_m);
  io.run();
  spdlog::info("echotwind stopped: {} datagrams in, {} accepted, {} rejected, {} soundings",
               hub.ingest.counters().datagrams, hub.ingest.counters().accepted, hub.ingest.counters().rejected_total(),
               hub.out.soundings);
  return 0;
}

}  // namespace echotwin::server
