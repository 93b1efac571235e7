#pragma once
// What every chart source answers at a point: depth below chart datum, local slope and sediment,
// or "no data" (std::nullopt). No data is never 0 m.

#include <optional>
#include <string>

#include "core/units.hpp"

namespace echotwin::core {

struct ChartSample {
  double depth_below_chart_datum_m = 0.0;  ///< positive down (m)
  double slope_deg = 0.0;                  ///< magnitude of the seabed gradient (degrees)
  double slope_azimuth_deg = 0.0;          ///< direction in which the seabed deepens (degrees true)
  std::string sediment;                    ///< seabed catalogue name, empty when unknown
  std::string source;                      ///< which source answered ("builtin", a file name, ...)
  friend bool operator==(const ChartSample&, const ChartSample&) = default;
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  /// The seabed at p, or std::nullopt when p is outside this source's coverage.
  virtual std::optional<ChartSample> sample(GeoPoint p) const = 0;
  /// A short name for logs and for ChartSample::source.
  virtual std::string name() const = 0;
};

}  // namespace echotwin::core
