#pragma once
// The scene's chart sources in priority order: the first that covers a point answers. With a
// corridor grid, points the grid can answer on its own never reach the sources.
//
// The grid may be built in the background (the daemon: set_chart_grid_in_background): until it is
// ready every query goes to the sources directly, so a ship sounds from its first ping on a long
// route; then the finished grid is handed over with one atomic store (release) that queries load
// (acquire), and it never changes after. Sources are added before the grid is built; queries may
// come from any thread (the sources are safe to read concurrently: rasters are in memory with their
// PROJ transformation under a mutex, S-57 cells are in memory).

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/chart/corridor_grid.hpp"
#include "core/chart/depth_source.hpp"
#include "core/chart/tide.hpp"
#include "core/scene/scene.hpp"

namespace echotwin::core {

class ChartStack final : public DepthSource {
 public:
  ChartStack() = default;
  /// Moves the sources, the grid and a build still running (its thread holds the sources and the
  /// grid's slot, not this object).
  ChartStack(ChartStack&&) noexcept = default;
  ChartStack& operator=(ChartStack&&) noexcept = default;
  /// Stops a background build still running (at its next tile) and waits for it.
  ~ChartStack() override = default;

  void add(std::unique_ptr<DepthSource> source) { sources_->push_back(std::move(source)); }
  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::optional<ChartSample> sample_without_slope(GeoPoint p) const override;
  std::string name() const override { return "stack"; }
  std::vector<PointTarget> point_targets() const override;
  /// The union of the sources' sediments, each name once.
  std::vector<std::string> sediments() const override;
  std::size_t size() const { return sources_->size(); }
  const DepthSource& source(std::size_t i) const { return *sources_->at(i); }

  /// The sources' answer, never the grid's.
  std::optional<ChartSample> sample_direct(GeoPoint p) const;
  /// Builds the corridor grid over the route from the sources as they are now, on this thread.
  void build_grid(const std::vector<GeoPoint>& route, CorridorGridOptions options);
  /// The same on a thread of its own; returns at once. grid() stays null (queries go to the
  /// sources) until the grid is complete. done (may be empty) is called on that thread with the
  /// grid, or with null and the reason when it could not be built.
  void build_grid_in_background(std::vector<GeoPoint> route, CorridorGridOptions options,
                                std::function<void(const CorridorGrid*, const std::string&)> done = {});
  /// The grid once it is complete, else null.
  const CorridorGrid* grid() const { return grid_->ready.load(std::memory_order_acquire); }
  /// True while a background build runs.
  bool grid_building() const { return grid_->building.load(std::memory_order_acquire); }

  /// Water level above chart datum (m) at t_s: add it to a chart depth for depth below surface.
  double water_level_m(double t_s) const { return tide_.height_above_chart_datum_m(t_s); }
  void set_tide(TideModel tide) { tide_ = std::move(tide); }

 private:
  using Sources = std::vector<std::unique_ptr<DepthSource>>;
  /// The grid's slot, shared with a background build.
  struct GridSlot {
    std::unique_ptr<CorridorGrid> grid;
    std::atomic<const CorridorGrid*> ready{nullptr};
    std::atomic<bool> building{false};
  };
  std::shared_ptr<Sources> sources_ = std::make_shared<Sources>();
  std::shared_ptr<GridSlot> grid_ = std::make_shared<GridSlot>();
  TideModel tide_;
  std::jthread builder_;  ///< last: destroyed (stop requested, joined) before the rest
};

/// One chart source from its scene entry; throws ChartError (file problems) or SceneError.
std::unique_ptr<DepthSource> make_chart_source(const ChartSourceConfig& config);

/// Where make_chart_stack reports the corridor grid's build (start, progress every few seconds,
/// done with its size and time), so a long start-up says what it is doing. The daemon sends it to
/// its log; unset, nothing is reported. Process-wide; set it before loading scenes.
void set_chart_load_log(std::function<void(const std::string&)> sink);

/// Whether make_chart_stack builds the corridor grid in the background (the daemon: start-up
/// within a second on any route) or before it returns (default: the tools and tests, whose answers
/// must not depend on how far a build has come). Process-wide; set it before loading scenes.
void set_chart_grid_in_background(bool background);

/// Builds the scene's chart sources, the tide and (scene.chart_grid) the corridor grid over the
/// scene's route. Throws SceneError naming the scene file, the source's JSON pointer, the chart
/// path and the reason when a source cannot be opened.
ChartStack make_chart_stack(const Scene& scene);

/// A source for the command line: "builtin", an S-57 cell (*.000 .. *.999), or a GDAL raster name.
std::unique_ptr<DepthSource> open_chart_source(const std::string& spec);

}  // namespace echotwin::core
