#pragma once
// Leading-edge bottom detection with tracking (acoustics.md §1.16): a real sounder reports the
// leading edge of the bottom echo (threshold crossing with a backstep from the peak), not the peak.
//
// Per ping: in the search window (the tracking gate while tracking, else everything past the
// blanking range) the strongest sample above min_peak_db sets the level; the first echo that comes
// within first_echo_db of it is the bottom (a multiple can be the strongest), its maximum over two
// pulse lengths the bottom echo's peak; going back up
// from it, the first sample below (peak - backstep_db) ends the echo, and the crossing between
// that sample and the next, interpolated in dB, is the leading edge. Its range is what the device
// measures with its sound-speed setting (Ping ranges already are), so a wrong setting gives the
// depth error it really causes. No echo in the gate for lost_after_pings pings drops the track.
//
// Re-acquisition: when the gate holds no echo, the whole range is searched too (a real sounder
// widens its search when bottom lock is lost, acoustics.md §1.16: "gate the search around the
// previous depth, reject jumps"). A bottom found there outside the gate is taken only when the
// next ping finds it again within a gate about it (two pings in a row), so one ping's stray echo
// (an interference spike, a fish school during a bubble drop-out) never moves the track, while a
// real jump (a repositioned ship, a cliff) is followed after two pings instead of
// lost_after_pings + 1.

#include <optional>

#include "core/echo/ping.hpp"

namespace echotwin::core {

struct DetectorSettings {
  double blanking_m = 0.5;        ///< no detection closer than this to the transducer (m)
  double min_peak_db = -35.0;     ///< displayed Sv (gain removed) a bottom peak must reach (dB)
  double backstep_db = 20.0;      ///< the leading edge lies this far below the peak (dB)
  /// The bottom is the first echo within this of the strongest (not a stronger multiple) (dB)
  double first_echo_db = 10.0;
  double gate_fraction = 0.15;    ///< tracking gate half-width as a fraction of the depth
  /// A first echo outside the gate this much stronger than the gate's (dB) is a candidate bottom
  /// even while the gate holds an echo: after a jump to shallower water the old gate can hold the
  /// new bottom's multiple, which is weaker than the bottom by 20 log |R_b| per bounce.
  double switch_db = 3.0;
  double gate_min_m = 1.5;        ///< ... and at least this (m)
  int lost_after_pings = 5;       ///< pings without a bottom in the gate before the track is dropped
  friend bool operator==(const DetectorSettings&, const DetectorSettings&) = default;
};

struct Detection {
  std::optional<double> depth_below_transducer_m;  ///< leading edge (m, device range); none this ping
  double confidence = 0.0;          ///< 0..1: peak margin over the threshold and agreement with the track
  double peak_range_m = 0.0;        ///< where the peak was (m), 0 without a detection
  double peak_db = 0.0;             ///< its level, gain removed (dB)
  bool tracking = false;            ///< a track exists (this ping's result may still be empty)
  int pings_without_bottom = 0;
  friend bool operator==(const Detection&, const Detection&) = default;
};

class BottomDetector {
 public:
  explicit BottomDetector(DetectorSettings s = {}) : s_(s) {}
  /// Detects in one ping and updates the track.
  Detection update(const Ping& ping);
  /// Detection in one ping without a track (whole range).
  static Detection detect_once(const Ping& ping, const DetectorSettings& s = {});
  void reset() { track_m_.reset(); candidate_m_.reset(); misses_ = 0; }
  const DetectorSettings& settings() const { return s_; }

  /// Detection in one ping between lo_m and hi_m below the transducer (a gate), without a track.
  static Detection detect_in(const Ping& ping, const DetectorSettings& s, double lo_m, double hi_m);

 private:
  DetectorSettings s_;
  double gate_m(double depth_m) const;
  std::optional<double> track_m_;
  std::optional<double> candidate_m_;  ///< a bottom seen outside the gate, waiting for confirmation
  int misses_ = 0;
};

}  // namespace echotwin::core
