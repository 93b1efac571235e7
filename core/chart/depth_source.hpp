#pragma once
// What every chart source answers at a point: depth below chart datum, local slope and sediment,
// or "no data" (std::nullopt). No data is never 0 m.

#include <optional>
#include <string>
#include <vector>

#include "core/units.hpp"

namespace echotwin::core {

/// The charted depth range of the area a point lies in (S-57 DEPARE/DRGARE DRVAL1, DRVAL2).
struct DepthBand {
  double drval1_m = 0.0;              ///< shallowest depth of the area below chart datum (m)
  std::optional<double> drval2_m;     ///< deepest depth of the area (m); unset when the cell leaves it open
  friend bool operator==(const DepthBand&, const DepthBand&) = default;
};

struct ChartSample {
  double depth_below_chart_datum_m = 0.0;  ///< positive down (m); negative is a drying height
  double slope_deg = 0.0;                  ///< magnitude of the seabed gradient (degrees)
  double slope_azimuth_deg = 0.0;          ///< direction in which the seabed deepens (degrees true)
  std::string sediment;                    ///< seabed catalogue name, empty when unknown
  std::string source;                      ///< which source answered ("builtin", a file name, ...)
  std::optional<DepthBand> band;           ///< set by sources that chart depth ranges (S-57)
  friend bool operator==(const ChartSample&, const ChartSample&) = default;
};

/// A strong point echo the chart knows of: S-57 OBSTRN, WRECKS, UWTROC, or a synthetic wreck.
struct PointTarget {
  GeoPoint position;
  std::optional<double> depth_below_chart_datum_m;  ///< S-57 VALSOU (m); unset when the cell gives none
  std::string kind;                                 ///< "OBSTRN", "WRECKS", "UWTROC", "wreck"
  friend bool operator==(const PointTarget&, const PointTarget&) = default;
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  /// The seabed at p, or std::nullopt when p is outside this source's coverage.
  virtual std::optional<ChartSample> sample(GeoPoint p) const = 0;
  /// As sample() but slope fields may be left 0: used when a caller derives the slope itself
  /// (the corridor grid), so that sources whose slope needs extra look-ups skip them.
  virtual std::optional<ChartSample> sample_without_slope(GeoPoint p) const { return sample(p); }
  /// A short name for logs and for ChartSample::source.
  virtual std::string name() const = 0;
  /// Point targets the echo engine may show; empty for sources that have none.
  virtual std::vector<PointTarget> point_targets() const { return {}; }
  /// Every sediment name sample() can report (ChartSample::sediment, empty ones left out), so the
  /// echo engine can check and build them at start-up (core/echo/scene_echo.hpp).
  virtual std::vector<std::string> sediments() const { return {}; }
};

}  // namespace echotwin::core
