#pragma once
// Units, conversions and the plain geographic value types every module shares.

#include <cmath>
#include <numbers>

namespace echotwin::core {

/// A geographic position on WGS 84. Latitude and longitude are always double, in that order.
struct GeoPoint {
  double lat_deg = 0.0;  ///< latitude (degrees, north positive)
  double lon_deg = 0.0;  ///< longitude (degrees, east positive)
  friend bool operator==(const GeoPoint&, const GeoPoint&) = default;
};

/// Local east-north coordinates about some origin (metres).
struct EastNorth {
  double east_m = 0.0;
  double north_m = 0.0;
  friend bool operator==(const EastNorth&, const EastNorth&) = default;
};

/// What a depth is measured from (STYLE.md: depth always says so).
enum class DepthRef { below_transducer, below_surface, below_keel, below_chart_datum };

// Exact definitions: international foot (1959) and fathom = 6 ft, as gpsd, OpenCPN and Signal K use.
inline constexpr double metres_per_foot = 0.3048;
inline constexpr double metres_per_fathom = 1.8288;
inline constexpr double metres_per_nautical_mile = 1852.0;
inline constexpr double seconds_per_hour = 3600.0;

constexpr double metres_to_feet(double m) { return m / metres_per_foot; }
constexpr double metres_to_fathoms(double m) { return m / metres_per_fathom; }
constexpr double knots_to_mps(double kn) { return kn * metres_per_nautical_mile / seconds_per_hour; }
constexpr double mps_to_knots(double mps) { return mps * seconds_per_hour / metres_per_nautical_mile; }
constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

/// Wraps an angle to [0, 360) degrees.
inline double wrap_360_deg(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  return w >= 360.0 ? 0.0 : w;
}

}  // namespace echotwin::core
