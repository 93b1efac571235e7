#include "core/chart/chart_stack.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "core/chart/chart_error.hpp"
#include "core/chart/raster_source.hpp"
#include "core/chart/route_depth_source.hpp"
#include "core/chart/s57_source.hpp"
#include "core/chart/synthetic_world.hpp"
#include "core/seabed/sediment.hpp"

namespace echotwin::core {

std::optional<ChartSample> ChartStack::sample_direct(GeoPoint p) const {
  for (const auto& s : *sources_) {
    if (auto r = s->sample(p)) return r;
  }
  return std::nullopt;
}

std::optional<ChartSample> ChartStack::sample(GeoPoint p) const {
  if (const CorridorGrid* g = grid()) {
    if (auto r = g->sample(p)) return r;
  }
  return sample_direct(p);
}

namespace {
/// The sources in order, without slope: what the grid samples (shared with a background build).
class SourcesWithoutSlope final : public DepthSource {
 public:
  explicit SourcesWithoutSlope(const std::vector<std::unique_ptr<DepthSource>>& s) : sources_(s) {}
  std::optional<ChartSample> sample(GeoPoint p) const override { return sample_without_slope(p); }
  std::optional<ChartSample> sample_without_slope(GeoPoint p) const override {
    for (const auto& s : sources_) {
      if (auto r = s->sample_without_slope(p)) return r;
    }
    return std::nullopt;
  }
  std::string name() const override { return "stack"; }

 private:
  const std::vector<std::unique_ptr<DepthSource>>& sources_;
};

/// Thrown from the progress callback to stop a background build (the stack is going away).
struct BuildStopped {};
}  // namespace

std::optional<ChartSample> ChartStack::sample_without_slope(GeoPoint p) const {
  return SourcesWithoutSlope(*sources_).sample_without_slope(p);
}

std::vector<PointTarget> ChartStack::point_targets() const {
  std::vector<PointTarget> out;
  for (const auto& s : *sources_) {
    auto t = s->point_targets();
    out.insert(out.end(), t.begin(), t.end());
  }
  return out;
}

std::vector<std::string> ChartStack::sediments() const {
  std::vector<std::string> out;
  for (const auto& s : *sources_)
    for (auto& n : s->sediments())
      if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(std::move(n));
  return out;
}

void ChartStack::build_grid(const std::vector<GeoPoint>& route, CorridorGridOptions options) {
  builder_ = {};  // a background build still running stops first
  // A fresh slot: the grid samples the sources, never an older grid, and a query holding the old
  // grid's pointer is not left with freed memory while this one is built.
  auto slot = std::make_shared<GridSlot>();
  slot->grid = std::make_unique<CorridorGrid>(SourcesWithoutSlope(*sources_), route, options);
  slot->ready.store(slot->grid.get(), std::memory_order_release);
  grid_ = std::move(slot);
}

void ChartStack::build_grid_in_background(std::vector<GeoPoint> route, CorridorGridOptions options,
                                          std::function<void(const CorridorGrid*, const std::string&)> done) {
  builder_ = {};
  grid_ = std::make_shared<GridSlot>();
  grid_->building.store(true, std::memory_order_release);
  builder_ = std::jthread([sources = sources_, slot = grid_, route = std::move(route), options = std::move(options),
                           done = std::move(done)](std::stop_token stop) mutable {
    auto progress = std::move(options.progress);
    options.progress = [&](std::size_t built, std::size_t total) {
      if (stop.stop_requested()) throw BuildStopped{};
      if (progress) progress(built, total);
    };
    std::string why;
    try {
      auto grid = std::make_unique<CorridorGrid>(SourcesWithoutSlope(*sources), route, options);
      slot->grid = std::move(grid);
      // The handover: everything the grid holds was written before this store; a query that
      // loads the pointer (acquire) sees it complete.
      slot->ready.store(slot->grid.get(), std::memory_order_release);
    } catch (const BuildStopped&) {
      why = "stopped";
    } catch (const std::exception& e) {
      why = e.what();  // std::bad_alloc on a huge corridor: the sources keep answering
    }
    slot->building.store(false, std::memory_order_release);
    if (done && why != "stopped") done(slot->ready.load(std::memory_order_acquire), why);
  });
}

namespace {

bool is_s57_name(const std::string& path) {
  // S-57 base cells end in .000, updates in .001 ... .999 (IHO S-57 Appendix B.1, 5.4).
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext.size() == 4 && std::isdigit(static_cast<unsigned char>(ext[1])) &&
         std::isdigit(static_cast<unsigned char>(ext[2])) && std::isdigit(static_cast<unsigned char>(ext[3]));
}

/// Every sediment name the source's scene entry gives must be in the seabed catalogue: the echo is
/// drawn from the named sediment's table, and a name the catalogue lacks has none (a scene error at
/// start-up, never a silent fallback to the default). S-57 cells name theirs by NATSUR code,
/// mapped to catalogue names (sediment_map.hpp).
void check_sediments(const ChartSourceConfig& c) {
  const std::string file = c.scene_file.empty() ? "<scene>" : c.scene_file;
  const std::string at = "/charts/" + std::to_string(c.index);
  auto check = [&](const std::string& name, const std::string& pointer) {
    if (name.empty() || find_sediment(name)) return;
    throw SceneError(file, at + pointer,
                     "unknown sediment '" + name + "': not in the seabed catalogue (see `echotwin model sediments`)");
  };
  if (c.kind == "builtin") {
    check(c.builtin.west_sediment, "/west_sediment");
    check(c.builtin.east_sediment, "/east_sediment");
    for (std::size_t k = 0; k < c.builtin.extra_channels.size(); ++k)
      check(c.builtin.extra_channels[k].sediment, "/extra_channels/" + std::to_string(k) + "/sediment");
    for (std::size_t k = 0; k < c.builtin.sediment_zones.size(); ++k)
      check(c.builtin.sediment_zones[k].sediment, "/sediment_zones/" + std::to_string(k) + "/sediment");
  } else {
    check(c.sediment, "/sediment");
  }
}

}  // namespace

std::unique_ptr<DepthSource> make_chart_source(const ChartSourceConfig& c) {
  check_sediments(c);
  if (c.kind == "builtin") return std::make_unique<SyntheticWorld>(c.builtin);
  if (c.kind == "s57") return std::make_unique<S57Source>(c.path);
  if (c.kind == "raster") {
    RasterOptions o;
    o.sign = c.depth_down ? GridSign::depth_down : GridSign::elevation_up;
    o.band = c.band;
    o.sediment = c.sediment;
    o.datum_offset_m = c.datum_offset_m;
    o.max_memory_bytes = c.max_memory_mb * 1024.0 * 1024.0;
    const std::string name = c.variable.empty() ? c.path : "NETCDF:\"" + c.path + "\":" + c.variable;
    return std::make_unique<RasterSource>(name, o);
  }
  if (c.kind == "route_depths") return std::make_unique<RouteDepthSource>(c.route_depths, c.corridor_half_width_m, c.sediment);
  throw SceneError(c.scene_file.empty() ? "<scene>" : c.scene_file, "/charts/" + std::to_string(c.index) + "/kind",
                   "unknown chart kind '" + c.kind + "'");
}

namespace {
std::function<void(const std::string&)>& chart_load_log() {
  static std::function<void(const std::string&)> sink;
  return sink;
}
}  // namespace

void set_chart_load_log(std::function<void(const std::string&)> sink) { chart_load_log() = std::move(sink); }

namespace {
std::atomic<bool> grid_in_background{false};
}  // namespace

void set_chart_grid_in_background(bool background) { grid_in_background.store(background); }

ChartStack make_chart_stack(const Scene& scene) {
  ChartStack stack;
  bool has_file_source = false;
  for (std::size_t i = 0; i < scene.charts.size(); ++i) {
    const auto& c = scene.charts[i];
    try {
      stack.add(make_chart_source(c));
    } catch (const ChartError& e) {
      throw SceneError(c.scene_file.empty() ? "<scene>" : c.scene_file, "/charts/" + std::to_string(i) + "/path",
                       "chart '" + e.path() + "': " + e.reason());
    }
    if (c.kind != "builtin") has_file_source = true;
  }
  stack.set_tide(scene.tide);
  const auto mode = scene.chart_grid.mode;
  const bool want = mode == ChartGridConfig::Mode::on || (mode == ChartGridConfig::Mode::automatic && has_file_source);
  if (want && scene.route.waypoints.size() >= 2) {
    auto route = scene.route.waypoints;
    if (scene.route.loop) route.push_back(route.front());
    CorridorGridOptions options{scene.chart_grid.cell_m, scene.chart_grid.corridor_half_width_m, 128, {}};
    using clock = std::chrono::steady_clock;
    const bool background = grid_in_background.load();
    // Copied: a background build logs from its own thread after this function has returned.
    const auto log = chart_load_log();
    if (log) {
      auto last = std::make_shared<clock::time_point>(clock::now());
      const auto t0 = *last;
      const std::size_t points = route.size();
      const double cell_m = options.cell_m;
      const int tile_cells = options.tile_cells;
      options.progress = [log, last, t0, points, cell_m, tile_cells, background](std::size_t done, std::size_t total) {
        const auto now = clock::now();
        char line[200];
        if (done == 1) {
          std::snprintf(line, sizeof line, "chart grid: building %zu tiles of %d x %d cells of %.1f m along %zu route points%s",
                        total, tile_cells, tile_cells, cell_m, points,
                        background ? " in the background; the chart sources answer until it is ready" : "");
          log(line);
        } else if (now - *last >= std::chrono::seconds(2) && done < total) {
          std::snprintf(line, sizeof line, "chart grid: %zu of %zu tiles (%.0f %%) after %.1f s", done, total,
                        100.0 * static_cast<double>(done) / static_cast<double>(total),
                        std::chrono::duration<double>(now - t0).count());
          log(line);
          *last = now;
        }
      };
    }
    const auto t0 = clock::now();
    auto report = [log, t0](const CorridorGrid* grid, const std::string& why) {
      if (!log) return;
      if (!grid) {
        log("chart grid: not built (" + why + "); the chart sources answer every query");
        return;
      }
      char line[200];
      std::snprintf(line, sizeof line, "chart grid: %zu tiles, %.1f MiB, built in %.2f s", grid->tile_count(),
                    static_cast<double>(grid->memory_bytes()) / (1024.0 * 1024.0),
                    std::chrono::duration<double>(clock::now() - t0).count());
      log(line);
    };
    if (background) {
      stack.build_grid_in_background(std::move(route), std::move(options), report);
    } else {
      stack.build_grid(route, options);
      report(stack.grid(), "");
    }
  }
  return stack;
}

std::unique_ptr<DepthSource> open_chart_source(const std::string& spec) {
  if (spec == "builtin") return std::make_unique<SyntheticWorld>();
  if (is_s57_name(spec)) return std::make_unique<S57Source>(spec);
  return std::make_unique<RasterSource>(spec);
}

}  // namespace echotwin::core
