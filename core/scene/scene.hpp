#pragma once
// The scene (DESIGN §5.7): own-ship and transducer geometry, chart sources, device settings and a
// route for the stand-in feed. Loaded from JSON (schema echotwin.scene/1); unknown keys are errors.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/chart/route_depth_source.hpp"
#include "core/chart/synthetic_world.hpp"
#include "core/chart/tide.hpp"
#include "core/echo/l0_image.hpp"
#include "core/geo/local_frame.hpp"
#include "core/echo/echo_config.hpp"
#include "core/echo/squat.hpp"
#include "core/scene/inputs_config.hpp"
#include "core/units.hpp"

namespace echotwin::core {

/// A configuration error: names the file, the JSON pointer of the offending key, and the reason.
class SceneError : public std::runtime_error {
 public:
  SceneError(std::string file, std::string pointer, std::string reason);
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, pointer_, reason_;
};

struct ShipConfig {
  std::string name = "own ship";
  double keel_draft_m = 3.0;  ///< keel depth below the waterline (m)
  /// Hull data for squat (core/echo/squat.hpp); absent: no squat.
  std::optional<SquatConfig> squat;
  friend bool operator==(const ShipConfig&, const ShipConfig&) = default;
};

struct TransducerConfig {
  double draft_m = 2.5;                  ///< transducer face depth below the waterline (m)
  std::vector<double> frequencies_hz{50000.0, 200000.0};
  double beam_width_deg = 12.0;          ///< full -3 dB beam width
  /// Transducer offset from the position reference point, ship frame (m): "fwd", "stbd", "down".
  /// draft_m gives the face's depth with the ship upright; roll and pitch turn the arm about the
  /// reference point, moving the face sideways and up or down (core/echo/scene_echo.hpp).
  LeverArm lever_arm_m;
  friend bool operator==(const TransducerConfig&, const TransducerConfig&) = default;
};

/// One chart source (docs/charts.md). kind: "builtin", "raster", "s57" or "route_depths".
struct ChartSourceConfig {
  std::string kind = "builtin";
  std::string path;              ///< raster/s57: resolved against the scene file's folder
  std::string variable;          ///< raster: NetCDF variable (opened as NETCDF:"path":variable)
  bool depth_down = false;       ///< raster: values are depths (positive down), not elevations
  int band = 1;                  ///< raster: band number
  double datum_offset_m = 0.0;   ///< raster: added to every depth (grid datum to chart datum)
  double max_memory_mb = 64.0;  ///< raster: the most the grid may hold in memory (MiB), checked before reading (RasterOptions)
  std::string sediment;          ///< raster/route_depths: sediment reported where it covers
  SyntheticWorldParams builtin;  ///< builtin: the world's parameters
  std::vector<RouteDepthPoint> route_depths;  ///< route_depths: the points, in sailing order
  double corridor_half_width_m = 500.0;       ///< route_depths: coverage either side of the route
  std::string scene_file;        ///< the scene file it came from and its index, for load errors
  std::size_t index = 0;
  friend bool operator==(const ChartSourceConfig&, const ChartSourceConfig&) = default;
};

/// The in-memory corridor grid (core/chart/corridor_grid.hpp). "auto": built when the scene has a
/// route and a file or route-depth source; the analytic builtin world is fast and exact without it.
struct ChartGridConfig {
  enum class Mode { automatic, on, off } mode = Mode::automatic;
  double cell_m = 5.0;
  double corridor_half_width_m = 500.0;
  friend bool operator==(const ChartGridConfig&, const ChartGridConfig&) = default;
};

/// What DPT's offset field refers to (IEC 61162-1: + transducer to waterline, - transducer to keel).
enum class DptOffsetRef { waterline, keel };

/// Which transducer frequencies the device runs: the lowest, the highest, or both side by side.
enum class FrequencyMode { low, high, dual };
/// Echogram display modes (FE-800 class): the whole range, a zoomed window about the bottom, or
/// that window with the bottom held on one line (bottom lock).
enum class DisplayMode { normal, zoom, bottom_lock };

/// Scene "device": the FE-800-class sounder's settings (core/sounder/device.hpp, docs/scene.md).
struct DeviceConfig {
  double range_m = 50.0;             ///< range scale in use (m); one of range_scales_m
  double alarm_depth_m = 5.0;        ///< shallow alarm below transducer (m)
  DptOffsetRef dpt_offset = DptOffsetRef::keel;
  double output_interval_s = 1.0;    ///< NMEA output period, as the FE-800 (1 s)
  double input_timeout_s = 5.0;      ///< position older than this blanks the depth
  /// Selectable range scales (m), ascending; IMO MSC.74(69) asks for 20 m and 200 m among them.
  std::vector<double> range_scales_m{5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 800.0};
  bool auto_range = false;           ///< pick the scale from the tracked depth
  double shift_m = 0.0;              ///< range shift: the display starts this far below the transducer
  int gain = 5;                      ///< user gain 0..9
  bool tvg = true;                   ///< time-varied gain (20 log R) on
  FrequencyMode frequency_mode = FrequencyMode::low;
  DisplayMode display_mode = DisplayMode::normal;
  double zoom_span_m = 10.0;         ///< height of the zoom / bottom-lock window (m)
  double sound_speed_mps = 1500.0;   ///< the device's sound-speed setting (IMO: 1500 m/s)
  std::size_t samples_per_ping = 1000;  ///< samples over the displayed range
  double max_ping_rate_hz = 2.0;     ///< upper bound of the repetition rate (pings per second)
  /// Transmit stagger as a fraction of the ping interval (odd pings leave this much after their
  /// tick, so a second-trace echo jumps between pings and the detector rejects it;
  /// core/echo/second_trace.hpp). 0: a regular schedule, second-trace echoes stay put.
  double ping_stagger_fraction = 0.1;
  double history_s = 900.0;          ///< echogram history kept (s); IMO: at least 15 min
  friend bool operator==(const DeviceConfig&, const DeviceConfig&) = default;
};

struct RouteConfig {
  double speed_kn = 8.0;
  std::vector<GeoPoint> waypoints;
  bool loop = true;  ///< sail back to the first waypoint after the last
  friend bool operator==(const RouteConfig&, const RouteConfig&) = default;
};

/// "fidelity": "auto" with "accuracy" (docs/scene.md "Fidelity from demand"): the daemon runs the
/// cheapest level whose errors against L3 (the shipped trade table, server/demand.hpp) are within
/// these limits, and the depth alone while nobody watches the echogram.
struct AccuracyBudget {
  double depth_error_m = 0.1;        ///< detected depth against L3's (m)
  double echo_level_error_db = 1.0;  ///< echo envelope RMS against L3's (dB), when the echogram is watched
  friend bool operator==(const AccuracyBudget&, const AccuracyBudget&) = default;
};

struct Scene {
  std::string name = "unnamed";
  ShipConfig ship;
  TransducerConfig transducer;
  std::vector<ChartSourceConfig> charts{ChartSourceConfig{}};
  ChartGridConfig chart_grid;
  TideModel tide;  ///< water level above chart datum
  DeviceConfig device;
  RouteConfig route;
  InputsConfig inputs;  ///< own-ship estimator: timeouts and per-source rules (inputs_config.hpp)
  EchoConfig echo;      ///< "fidelity", "water", "phenomena" (core/scene/echo_config.hpp)
  L0ImageConfig l0_image;  ///< the seed's image method (fidelity L0, core/echo/l0_image.hpp)
  /// Set by "fidelity": "auto": the daemon picks the level (echo.fidelity is then L3, the ceiling,
  /// which tools that run one level, such as render and tradeoff, use).
  std::optional<AccuracyBudget> fidelity_auto;
  friend bool operator==(const Scene&, const Scene&) = default;
};

/// Parses scene JSON text. `file` names the origin in errors; relative paths resolve against `base_dir`.
Scene parse_scene(const std::string& json_text, const std::string& file, const std::string& base_dir);
/// Reads and parses a scene file; throws SceneError naming the file on any problem.
Scene load_scene_file(const std::string& path);
/// The scene compiled into the binaries (scenes/default.json).
Scene embedded_default_scene();
/// The text of the embedded default scene.
const char* embedded_default_scene_json();

}  // namespace echotwin::core
