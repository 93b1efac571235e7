#pragma once
// Own-ship state: what the inputs last said about the ship, each quantity with the time it was
// received, so that stale inputs can be told from fresh ones.

#include <optional>

#include "core/units.hpp"

namespace echotwin::core {

template <class T>
struct Timed {
  T value{};
  double t_s = 0.0;  ///< when the value was observed (s, UTC epoch)
  friend bool operator==(const Timed&, const Timed&) = default;
};

struct OwnShipState {
  std::optional<Timed<GeoPoint>> position;  ///< of the position reference point (GNSS antenna)
  std::optional<Timed<double>> heading_deg; ///< true heading
  std::optional<Timed<double>> sog_kn;      ///< speed over ground
  std::optional<Timed<double>> cog_deg;     ///< course over ground
  friend bool operator==(const OwnShipState&, const OwnShipState&) = default;
};

/// Holds the latest value of each quantity. The full estimator (interpolation, dead reckoning,
/// source priority) builds on this.
class OwnShipTracker {
 public:
  void set_position(GeoPoint p, double t_s) { state_.position = Timed<GeoPoint>{p, t_s}; }
  void set_heading(double heading_deg, double t_s) { state_.heading_deg = Timed<double>{heading_deg, t_s}; }
  void set_sog(double sog_kn, double t_s) { state_.sog_kn = Timed<double>{sog_kn, t_s}; }
  void set_cog(double cog_deg, double t_s) { state_.cog_deg = Timed<double>{cog_deg, t_s}; }
  const OwnShipState& state() const { return state_; }

 private:
  OwnShipState state_;
};

}  // namespace echotwin::core
