// echotwin render: an echogram picture and per-ping soundings, offline (DESIGN §5.6, issue 6).
//   render --scene S [--input NMEA_LOG] --pings N --fidelity L0..L3 --png OUT [--csv OUT]
//          [--samples OUT] [--seed N] [--palette fe800-16|fe800-8|ek500] [--width W] [--height H]
// Without --input the ship sails the scene's route at the route's speed from its first waypoint,
// upright; with --input the own-ship estimator is fed the log and each ping reads its state at the
// ping time. Pings follow the device's schedule (core/sounder/device.hpp). Every random draw goes
// through one generator seeded with --seed, so the same scene, input and seed give the same bytes.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "clients/cli/command.hpp"
#include "core/chart/chart_stack.hpp"
#include "core/echo/l0_image.hpp"
#include "core/echo/scene_echo.hpp"
#include "core/geo/local_frame.hpp"
#include "core/render/echogram.hpp"
#include "core/scene/scene.hpp"
#include "core/ship/own_ship.hpp"
#include "core/ship/route.hpp"
#include "core/sounder/device.hpp"
#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/decode.hpp"
#include "protocol/nmea/observe.hpp"

// The physics half of issue 6 (the L1-L3 engine and bottom detection) lands separately; until its
// scene keys and detector exist, only L0 renders and detection columns stay empty.
#if __has_include("core/scene/echo_config.hpp") && __has_include("core/detection/bottom_detector.hpp")
#define ECHOTWIN_HAVE_ENGINE 1
#include "core/detection/bottom_detector.hpp"
#include "core/echo/engine.hpp"
#else
#define ECHOTWIN_HAVE_ENGINE 0
#endif

namespace echotwin::cli {

namespace {

struct RenderArgs {
  std::string scene_path;
  std::string input;
  long pings = 0;
  std::string fidelity;
  std::string png;
  std::string csv;
  std::string samples;
  std::uint64_t seed = 1;
  std::string palette = "fe800-16";
  int width = 600;
  int height = 400;
  int pixels_per_ping = 0;  // 0: fill the width when there are few pings
  double min_db = -70.0;
  double max_db = -10.0;
};

/// Makes pings at one level: L0 from the scene's "l0_image", L1-L3 from the echo engine.
class PingMaker {
 public:
  PingMaker(const core::Scene& scene, core::Fidelity f, const core::ChartStack& chart,
            std::vector<core::ChannelSettings> channels, std::uint64_t seed)
      : fidelity_(f), l0_(scene.l0_image) {
#if ECHOTWIN_HAVE_ENGINE
    if (f != core::Fidelity::l0) {
      core::EchoConfig cfg = scene.echo;
      cfg.fidelity = f;
      // The charts' sediments and point targets, and the world's seed (speckle fixed per footprint
      // cell), through the wiring the daemon shares (core/echo/scene_echo.hpp).
      engine_ = std::make_unique<core::EchoEngine>(core::make_scene_engine(cfg, chart, std::move(channels), seed));
    }
#else
    (void)chart;
    (void)channels;
    (void)seed;
#endif
  }
  static bool available(core::Fidelity f) { return f == core::Fidelity::l0 || ECHOTWIN_HAVE_ENGINE; }

  core::Ping ping(const core::PingInput& in, const core::ChannelSettings& ch, core::ShipRng& rng) {
#if ECHOTWIN_HAVE_ENGINE
    if (engine_) return engine_->ping(in, ch, rng);
#endif
    return l0_.ping(in, ch, rng);
  }
  core::WaterProperties water(const core::Scene& scene) const {
#if ECHOTWIN_HAVE_ENGINE
    return scene.echo.water_properties();
#else
    (void)scene;
    return {};
#endif
  }

 private:
  core::Fidelity fidelity_;
  core::L0ImageEngine l0_;
#if ECHOTWIN_HAVE_ENGINE
  std::unique_ptr<core::EchoEngine> engine_;
#endif
};

/// Detection of one channel's pings (leading edge with tracking) where core/detection exists.
class Detector {
 public:
  struct Result {
    std::optional<double> depth_m;
    double confidence = 0.0;
  };
  Result update(const core::Ping& p) {
#if ECHOTWIN_HAVE_ENGINE
    const auto d = det_.update(p);
    return {d.depth_below_transducer_m, d.confidence};
#else
    (void)p;
    return {};
#endif
  }

 private:
#if ECHOTWIN_HAVE_ENGINE
  core::BottomDetector det_;
#endif
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string opt_fmt(const std::optional<double>& v) { return v ? fmt("%.3f", *v) : std::string(); }

int run_render(const RenderArgs& a) {
  const auto fidelity = core::parse_fidelity(a.fidelity);
  if (!fidelity) {
    std::cerr << "echotwin render: --fidelity must be L0, L1, L2 or L3, got '" << a.fidelity << "'\n";
    return 2;
  }
  if (!PingMaker::available(*fidelity)) {
    std::cerr << "echotwin render: fidelity " << core::fidelity_name(*fidelity)
              << " is not available yet in this build (the L1-L3 engine and bottom detection are not in it); use L0\n";
    return 3;
  }
  if (a.pings <= 0 || a.pings > 10'000'000) {
    std::cerr << "echotwin render: --pings must be between 1 and 10000000\n";
    return 2;
  }
  const auto palette = core::palette_by_name(a.palette);
  if (!palette) {
    std::cerr << "echotwin render: unknown palette '" << a.palette << "' (fe800-16, fe800-8, ek500)\n";
    return 2;
  }
  core::Scene scene;
  std::unique_ptr<core::ChartStack> chart;
  std::unique_ptr<core::SounderDevice> device;
  std::unique_ptr<PingMaker> maker;
  try {
    scene = core::load_scene_file(a.scene_path);
    chart = std::make_unique<core::ChartStack>(core::make_chart_stack(scene));
    device = std::make_unique<core::SounderDevice>(scene);
    maker = std::make_unique<PingMaker>(scene, *fidelity, *chart, device->channels(), a.seed);
  } catch (const std::exception& e) {
    std::cerr << "echotwin render: " << e.what() << "\n";
    return 2;
  }

  std::ofstream csv, samples;
  if (!a.csv.empty()) {
    csv.open(a.csv, std::ios::binary | std::ios::trunc);
    if (!csv) return std::cerr << "echotwin render: cannot write '" << a.csv << "'\n", 2;
    csv << "ping,t_s,true_depth_below_transducer_m,detected_depth_below_transducer_m,confidence,sediment\n";
  }
  if (!a.samples.empty()) {
    samples.open(a.samples, std::ios::binary | std::ios::trunc);
    if (!samples) return std::cerr << "echotwin render: cannot write '" << a.samples << "'\n", 2;
  }

  core::ShipRng rng(a.seed);
  std::vector<Detector> detectors(device->channels().size());
  const core::WaterProperties water = maker->water(scene);
  long done = 0;

  const auto one_ping = [&](double t_s, const core::ShipPose& pose) {
    // The lever arm under the attitude and the chart under the transducer, as the daemon's pings
    // (core/echo/scene_echo.hpp).
    core::PingInput in = core::scene_ping_input(scene, *chart, pose, t_s);
    in.ping_number = static_cast<std::uint64_t>(done);
    in.water = water;
    const auto channels = device->channels();
    if (detectors.size() != channels.size()) detectors.assign(channels.size(), Detector{});
    for (std::size_t k = 0; k < channels.size(); ++k) {
      const core::Ping p = maker->ping(in, channels[k], rng);
      const auto det = detectors[k].update(p);
      device->on_ping(p, det.depth_m);
      if (k != 0) continue;  // the files hold the primary channel
      if (csv.is_open())
        csv << done << ',' << fmt("%.3f", t_s) << ',' << opt_fmt(p.true_depth_below_transducer_m) << ','
            << opt_fmt(det.depth_m) << ',' << fmt("%.3f", det.confidence) << ',' << p.sediment << '\n';
      if (samples.is_open()) {
        samples << done << ',' << fmt("%.4f", p.range_start_m) << ',' << fmt("%.6f", p.range_step_m);
        for (float v : p.samples_db) samples << ',' << fmt("%.2f", v);
        samples << '\n';
      }
    }
    ++done;
  };

  double next_t = 0.0;
  if (a.input.empty()) {
    if (scene.route.waypoints.size() < 2) {
      std::cerr << "echotwin render: the scene has no route (route.waypoints) and no --input was given\n";
      return 2;
    }
    const core::Route route(scene.route);
    const double speed = core::knots_to_mps(scene.route.speed_kn);
    for (; done < a.pings; next_t = device->next_ping_t_s(next_t)) {
      const auto rp = route.pose_at(speed * next_t);
      one_ping(next_t, {rp.position, rp.heading_deg, 0.0, 0.0, 0.0, speed});
    }
  } else {
    std::ifstream log(a.input, std::ios::binary);
    if (!log) return std::cerr << "echotwin render: cannot open '" << a.input << "'\n", 2;
    core::OwnShipTracker tracker(scene.inputs);
    protocol::FrameOptions lenient;
    lenient.allow_missing_checksum = true;
    bool started = false;
    std::string line;
    // Each ping waits until the log has passed its time, so the state is interpolated, not extrapolated.
    const auto ping_due = [&] {
      const auto last = tracker.last_t_s();
      if (!last) return;
      if (!started) {
        next_t = *last;
        started = true;
      }
      while (done < a.pings && next_t <= *last) {
        const auto st = tracker.state_at(next_t);
        if (st.position) {
          core::ShipPose pose{st.position->value,
                              st.heading_deg ? std::optional<double>(st.heading_deg->value) : std::nullopt,
                              st.roll_deg ? st.roll_deg->value : 0.0,
                              st.pitch_deg ? st.pitch_deg->value : 0.0,
                              st.heave_m ? st.heave_m->value : 0.0,
                              st.sog_kn ? core::knots_to_mps(st.sog_kn->value) : 0.0};
          one_ping(next_t, pose);
        }
        next_t = device->next_ping_t_s(next_t);
      }
    };
    while (done < a.pings && std::getline(log, line)) {
      while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      protocol::for_each_sentence(line, lenient, [&](protocol::Result<protocol::TaggedSentence>&& r) {
        if (!r) return;
        auto d = protocol::decode_sentence(r->sentence);
        if (!d) return;
        const core::SourceInfo src{{}, r->tag ? r->tag->source : std::string_view{}, r->sentence.talker, protocol::decoded_kind(*d)};
        tracker.observe(protocol::observations_of(*d, r->tag ? &*r->tag : nullptr), src, 0.0);
      });
      ping_due();
    }
    if (done < a.pings)
      std::cerr << "echotwin render: the input ended after " << done << " of " << a.pings << " pings\n";
  }

  if (!ECHOTWIN_HAVE_ENGINE && csv.is_open())
    std::cerr << "echotwin render: bottom detection is not in this build; the detected depth column is empty\n";

  core::RenderOptions o;
  o.palette = *palette;
  o.width_px = a.width;
  o.height_px = a.height;
  o.min_db = a.min_db;
  o.max_db = a.max_db;
  const int panels = static_cast<int>(device->channels().size());
  const int plot_w = (a.width - 2 * panels) / panels - o.scale_margin_px;
  const long shown = std::min<long>(static_cast<long>(device->history().size()) / panels, std::max(done, 1L));
  o.pixels_per_ping = a.pixels_per_ping > 0 ? a.pixels_per_ping
                                           : std::max(1, static_cast<int>(std::lround(double(plot_w) / double(std::max(shown, 1L)))));
  const core::Image img = core::render_device(*device, o);
  if (const auto err = core::write_png(img, a.png)) {
    std::cerr << "echotwin render: " << *err << "\n";
    return 2;
  }
  return done > 0 ? 0 : 1;
}

const RegisterCommand reg([](CLI::App& root) {
  auto args = std::make_shared<RenderArgs>();
  auto* sub = root.add_subcommand("render", "Render an echogram (PNG) and per-ping soundings (CSV), offline");
  sub->add_option("--scene", args->scene_path, "Scene file")->required()->check(CLI::ExistingFile);
  sub->add_option("--input", args->input, "NMEA log driving the own ship (default: sail the scene's route)")
      ->check(CLI::ExistingFile);
  sub->add_option("--pings", args->pings, "Number of pings")->required();
  sub->add_option("--fidelity", args->fidelity, "L0, L1, L2 or L3")->required();
  sub->add_option("--png", args->png, "Echogram picture to write")->required();
  sub->add_option("--csv", args->csv,
                  "Per-ping soundings: ping,t_s,true_depth_below_transducer_m,detected_depth_below_transducer_m,confidence,"
                  "sediment (the seabed the echo was drawn from)");
  sub->add_option("--samples", args->samples, "Per-ping samples: ping,range_start_m,range_step_m,db0,db1,...");
  sub->add_option("--seed", args->seed, "Seed of the ship's random generator (default 1)");
  sub->add_option("--palette", args->palette, "fe800-16 (default), fe800-8 or ek500");
  sub->add_option("--width", args->width, "Image width (px)")->check(CLI::Range(64, 8192));
  sub->add_option("--height", args->height, "Image height (px)")->check(CLI::Range(32, 8192));
  sub->add_option("--pixels-per-ping", args->pixels_per_ping, "Columns per ping (default: fill the width)")
      ->check(CLI::Range(1, 64));
  sub->add_option("--min-db", args->min_db, "Level of the weakest colour (dB, default -70)");
  sub->add_option("--max-db", args->max_db, "Level of the strongest colour (dB, default -10)");
  sub->callback([args] {
    const int rc = run_render(*args);
    if (rc != 0) throw ExitStatus{rc};
  });
});

}  // namespace

}  // namespace echotwin::cli
