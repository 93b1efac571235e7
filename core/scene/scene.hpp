#pragma once
// The scene (DESIGN §5.7): own-ship and transducer geometry, chart sources, device settings and a
// route for the stand-in feed. Loaded from JSON (schema echotwin.scene/1); unknown keys are errors.

#include <stdexcept>
#include <string>
#include <vector>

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
  friend bool operator==(const ShipConfig&, const ShipConfig&) = default;
};

struct TransducerConfig {
  double draft_m = 2.5;                  ///< transducer face depth below the waterline (m)
  std::vector<double> frequencies_hz{50000.0, 200000.0};
  double beam_width_deg = 12.0;          ///< full -3 dB beam width
  friend bool operator==(const TransducerConfig&, const TransducerConfig&) = default;
};

struct ChartSourceConfig {
  std::string kind = "builtin";  ///< "builtin" for now; grids and S-57 follow
  std::string path;              ///< resolved against the scene file's folder
  friend bool operator==(const ChartSourceConfig&, const ChartSourceConfig&) = default;
};

/// What DPT's offset field refers to (IEC 61162-1: + transducer to waterline, - transducer to keel).
enum class DptOffsetRef { waterline, keel };

struct DeviceConfig {
  double range_m = 50.0;             ///< range scale in use (m)
  double alarm_depth_m = 5.0;        ///< shallow alarm below transducer (m)
  DptOffsetRef dpt_offset = DptOffsetRef::keel;
  double output_interval_s = 1.0;    ///< NMEA output period, as the FE-800 (1 s)
  double input_timeout_s = 5.0;      ///< position older than this blanks the depth
  friend bool operator==(const DeviceConfig&, const DeviceConfig&) = default;
};

struct RouteConfig {
  double speed_kn = 8.0;
  std::vector<GeoPoint> waypoints;
  bool loop = true;  ///< sail back to the first waypoint after the last
  friend bool operator==(const RouteConfig&, const RouteConfig&) = default;
};

struct Scene {
  std::string name = "unnamed";
  ShipConfig ship;
  TransducerConfig transducer;
  std::vector<ChartSourceConfig> charts{ChartSourceConfig{}};
  DeviceConfig device;
  RouteConfig route;
  InputsConfig inputs;  ///< own-ship estimator: timeouts and per-source rules (inputs_config.hpp)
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
