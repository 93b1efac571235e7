#pragma once
// What one input sentence says about the own ship, as plain values: the quantities it measured and
// the time it carries. protocol/nmea/observe.cpp turns decoded sentences into these; the estimator
// (core/ship/own_ship.hpp) consumes them. Header-only, so echotwin_protocol links nothing of core.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "core/units.hpp"

namespace echotwin::core {

enum class Quantity : std::uint8_t {
  position,  ///< GeoPoint of the position reference point
  heading,   ///< true heading (deg)
  sog,       ///< speed over ground (kn)
  cog,       ///< course over ground (deg true)
  rot,       ///< rate of turn (deg/min, + bow to starboard)
  stw,       ///< speed through water (kn)
  roll,      ///< roll (deg, + starboard down, as OpenCPN's XDR ROLL reading "to starboard")
  pitch,     ///< pitch (deg, + bow up)
  heave,     ///< heave (m, + up)
};
inline constexpr std::size_t quantity_count = 9;

constexpr std::string_view quantity_name(Quantity q) {
  switch (q) {
    case Quantity::position: return "position";
    case Quantity::heading: return "heading";
    case Quantity::sog: return "sog";
    case Quantity::cog: return "cog";
    case Quantity::rot: return "rot";
    case Quantity::stw: return "stw";
    case Quantity::roll: return "roll";
    case Quantity::pitch: return "pitch";
    case Quantity::heave: return "heave";
  }
  return "unknown";
}

struct Observation {
  Quantity quantity = Quantity::heading;
  double value = 0.0;     ///< in the unit of the quantity (all but position)
  GeoPoint position{};    ///< for Quantity::position
  friend bool operator==(const Observation&, const Observation&) = default;
};

/// The time information a sentence (and its TAG block) carries; each part may be missing.
struct SentenceTime {
  std::optional<double> epoch_s;        ///< full UTC time: TAG c:, ZDA time + date (s, Unix epoch)
  std::optional<double> time_of_day_s;  ///< UTC time of day only: GGA, RMC, GLL, GNS, PASHR (s)
  std::optional<double> date_epoch_s;   ///< midnight UTC of a date the sentence gives: RMC, ZDA (s)
  friend bool operator==(const SentenceTime&, const SentenceTime&) = default;
};

/// Everything one sentence contributes. Six is the most any supported sentence gives (PSXN,23 and
/// PASHR: heading, roll, pitch, heave).
struct SentenceObservations {
  static constexpr std::size_t capacity = 6;
  std::array<Observation, capacity> items{};
  std::size_t count = 0;
  SentenceTime time;

  void add(Quantity q, double v) {
    if (count < capacity) items[count++] = Observation{q, v, {}};
  }
  void add_position(GeoPoint p) {
    if (count < capacity) items[count++] = Observation{Quantity::position, 0.0, p};
  }
};

}  // namespace echotwin::core
