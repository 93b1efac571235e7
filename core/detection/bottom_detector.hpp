#pragma once
// Leading-edge bottom detection with tracking (acoustics.md §1.16): a real sounder reports the
// leading edge of the bottom echo (threshold crossing with a backstep from the peak), not the peak.
//
// An echo is a candidate only where it stands out of the noise, not where its displayed level is
// high: after TVG the noise floor rises by 20 log R + 2 alpha R (acoustics.md §1.9, "noise fog"),
// so on a deep scale over out-of-reach water every late sample is loud and none is an echo. Per
// sample the detector estimates the local noise from the ping itself (noise_profile: the mean
// intensity of the samples just before it, extrapolated along their rise), and a sample is a
// candidate when
//   - its displayed level (gain included) reaches min_peak_db: the gain acts as on a real sounder,
//     too little and a weak (deep) bottom falls below the detector's fixed display threshold;
//   - it stands min_snr_db above the local noise (the false-alarm derivation is at the default);
//   - it has an echo's shape: it stays above (noise + min_snr_db - shape_db) for at least half a
//     pulse length, which a single noise sample does not.
// So too much gain passes every echo to the noise test, which clutter (a layer, a school, another
// ship's pulse) can pass while noise almost never does.
//
// Before that, per ping: interference rejection against the previous ping(s) of the channel
// (DetectorSettings::reject_interference), and the blanking, which follows the pulse and the
// transducer's ring-down (zero_line_end); past it an echo must stand out of the ring-down's
// extrapolation too. docs/model.md "Bottom detection" (Blanking, Another sounder's pulses).
//
// Per ping: among the candidates in the search window (the tracking gate while tracking, else
// everything past the blanking range) the strongest sets the level; the first candidate that
// comes within first_echo_db of it is the bottom (a multiple can be the strongest; in the gate,
// the candidate nearest the track), its maximum
// over two pulse lengths the bottom echo's peak; going back up from it, the first sample below
// (peak - backstep_db) ends the echo, and the crossing between that sample and the next,
// interpolated in dB, is the leading edge. Its range is what the device measures with its
// sound-speed setting (Ping ranges already are), so a wrong setting gives the depth error it really
// causes. Confidence comes from the peak's signal-to-noise ratio. No echo in the gate for
// lost_after_pings pings drops the track.
//
// Re-acquisition: when the gate holds no echo, the whole range is searched too (a real sounder
// widens its search when bottom lock is lost, acoustics.md §1.16: "gate the search around the
// previous depth, reject jumps"). A bottom found there outside the gate is taken only when the
// next ping finds it again within a gate about it (two pings in a row), so one ping's stray echo
// (an interference spike, a fish school during a bubble drop-out) never moves the track, while a
// real jump (a repositioned ship, a cliff) is followed after two pings instead of
// lost_after_pings + 1.

#include <limits>
#include <optional>
#include <vector>

#include "core/echo/ping.hpp"

namespace echotwin::core {

struct DetectorSettings {
  /// The blanking's floor: no detection closer than this to the transducer (m), whatever the
  /// ping's own blanking (zero_line_end: the pulse and the transducer's ring-down) leaves. 0.3 m:
  /// our choice, the depth under which the chart path also gives none (core/sounder/sounding.cpp);
  /// IMO MSC.74(69) Annex 4 asks for clearances from 2 m.
  double blanking_m = 0.3;
  /// Displayed level (gain included, dB re the scene's reference) a bottom peak must reach: the
  /// detector's fixed threshold on what the display shows. At gain 5 (0 dB) the bottom's mean Sv
  /// must reach -35 dB; each gain step moves that by the scene's dB per step. Our choice.
  double min_peak_db = -35.0;
  /// Peak over the local noise estimate (the mean intensity of the samples before it,
  /// noise_profile) (dB). Receiver noise after the envelope detector is exponential in intensity
  /// (acoustics.md §1.11), so one sample exceeds x times the mean with probability e^-x; 15 dB
  /// (x = 31.6) gives 2e-14 per sample. The estimate's own error (a mean of 64 samples +-0.5 dB,
  /// its extrapolation +-0.2 dB) is covered four times over: 2.4 dB low, x = 18.2, still 1e-8 per
  /// sample, 1e-4 per ping of 10^4 samples.
  double min_snr_db = 15.0;
  /// Echo shape: the candidate stays above (noise + min_snr_db - shape_db) for half a pulse length.
  /// A noise sample's neighbour passes that with probability e^-(10^((15-6)/10)) = 4e-4.
  double shape_db = 6.0;
  /// Confidence is (SNR - min_snr_db) / confident_over_db, at least min_confidence: an echo this far
  /// over the threshold cannot be noise (false-alarm probability below 1e-30 per sample).
  double confident_over_db = 20.0;
  double min_confidence = 0.05;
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
  /// Second-trace rejection (docs/model.md "Second-trace echoes"). When the device staggers its
  /// transmissions (Ping::settings.ping_stagger_s > 0, core/echo/second_trace.hpp), an earlier
  /// transmission's bottom drawn at a false shallow range jumps by c s between consecutive pings
  /// while a bottom stays, so a new bottom (a first acquisition or a re-acquisition) is taken only
  /// when the previous ping put its whole-range pick within same_range_m of it:
  /// max(gate_min_m, same_range_fraction x range). 5 % covers a true bottom's change from ping to
  /// ping (a 10 deg slope under a ship making 10 kn at 2 pings/s: 0.45 m at 10 m and up; heave
  /// between two pings; the speckled pick's scatter of about a pulse length, within gate_min_m),
  /// while the device's stagger (0.1 T, at most T minus the receive window) moves a second-trace
  /// echo by 0.1 c T > 0.2 x the range scale. Without a stagger nothing distinguishes the two.
  bool reject_second_trace = true;
  double same_range_fraction = 0.05;
  /// The detector's own interference rejection (docs/model.md "Bottom detection": "Another
  /// sounder's pulses"): each sample counts at most at the strongest level one of the two previous
  /// pings of the channel had within interference_window_m of its range (gain removed). Another
  /// sounder's pulse arrives at a range that moves from ping to ping (its interval is not ours); the
  /// bottom, a layer, a school persist. 0.4 m: our choice, the bottom's range change between two
  /// pings (heave about 1 m/s and a 10 deg slope under 10 kn, 0.9 m/s, at a quarter of a second
  /// between pings), and an unrejected pulse right before the bottom can then move the leading
  /// edge by at most that, inside IMO's 0.5 m. At least two samples on coarse scales.
  bool reject_interference = true;
  double interference_window_m = 0.4;
  /// A previous ping older than this (or from another frequency, TVG setting) is no reference (s).
  double interference_max_age_s = 5.0;
  friend bool operator==(const DetectorSettings&, const DetectorSettings&) = default;
};

struct Detection {
  std::optional<double> depth_below_transducer_m;  ///< leading edge (m, device range); none this ping
  double confidence = 0.0;          ///< 0..1: the peak's SNR over the threshold, agreement with the track
  double peak_range_m = 0.0;        ///< where the peak was (m), 0 without a detection
  double peak_db = 0.0;             ///< its level, gain removed (dB)
  double snr_db = 0.0;              ///< the peak over the local noise estimate (dB), 0 without a detection
  bool tracking = false;            ///< a track exists (this ping's result may still be empty)
  int pings_without_bottom = 0;
  friend bool operator==(const Detection&, const Detection&) = default;
};

/// The end of the transmission (zero) line (docs/model.md "Bottom detection": "Blanking"): the
/// sample where the receiver, after the transmit pulse (device range 0 to c tau / 2) and the
/// transducer's ring-down falling from it, has fallen to the noise, or where an echo rises out of
/// the ring-down: walking from the pulse's end, the first sample after which the level no longer
/// falls. Without a zero line (the ring-down not drawn) that is a sample or two past the pulse.
/// The ring-down's fall over the last samples before it (dB per sample, <= 0) is returned in
/// ring_slope_db, 0 when it was not measured (fewer than three falling samples).
struct ZeroLineEnd {
  std::size_t first_sample = 0;  ///< first sample past the blanking (== size() when none)
  double level_db = -1e300;      ///< the ring-down's level at first_sample (its minimum)
  double ring_slope_db = 0.0;    ///< its fall per sample just before (dB, <= 0)
};
ZeroLineEnd zero_line_end(const std::vector<float>& samples_db, const Ping& ping);

/// The local noise estimate per sample (displayed dB, like samples_db), from the ping alone:
/// sample k's estimate is the mean intensity of the noise_block_samples() samples that end a
/// guard (1.5 pulse lengths) before k, extrapolated to k along their rise (measured against the
/// window two widths earlier, or between the window's halves near the start; never falling: after
/// TVG noise does not fall with range). The first few samples, with nothing before them, take the
/// window a guard after them. Empty for an empty ping.
std::vector<float> noise_profile(const Ping& ping);
/// The same over samples_db (the ping's, or its samples after interference rejection), using no
/// sample before first_sample (the blanked zero line) in any window.
std::vector<float> noise_profile(const std::vector<float>& samples_db, const Ping& ping, std::size_t first_sample);
std::size_t noise_block_samples(std::size_t samples);

class BottomDetector {
 public:
  explicit BottomDetector(DetectorSettings s = {}) : s_(s) {}
  /// Detects in one ping and updates the track.
  Detection update(const Ping& ping);
  /// Detection in one ping without a track (whole range).
  static Detection detect_once(const Ping& ping, const DetectorSettings& s = {});
  void reset() {
    track_m_.reset();
    candidate_m_.reset();
    last_pick_m_.reset();
    misses_ = 0;
    previous_.clear();
  }
  const DetectorSettings& settings() const { return s_; }

  /// Detection in one ping between lo_m and hi_m below the transducer (a gate), without a track.
  static Detection detect_in(const Ping& ping, const DetectorSettings& s, double lo_m, double hi_m);

 private:
  /// What the detector reads of one ping: its samples (after interference rejection), the noise
  /// estimate over them, the blanking and the ring-down's extrapolation past it.
  struct Prepared {
    std::vector<float> x;
    std::vector<float> noise;
    ZeroLineEnd zero;
    bool persistent = false;  ///< interference rejection ran: every echo in x was in a previous ping
    /// In the tracking gate: the echo nearest the track is the bottom, not the gate's first strong
    /// one (another sounder's pulse that survived rejection can lie ahead of it); NaN: none.
    double near_m = std::numeric_limits<double>::quiet_NaN();
  };
  static Prepared prepare(const Ping& ping, std::vector<float> samples_db);
  static Detection detect_in(const Ping& ping, const Prepared& pp, const DetectorSettings& s, double lo_m, double hi_m);
  /// A previous raw ping of the channel, gain removed, kept as interference rejection's reference.
  struct Reference {
    double t_s = 0.0, frequency_hz = 0.0, range_start_m = 0.0, range_step_m = 0.0;
    bool tvg = true;
    std::vector<float> samples_db;  ///< gain removed
  };
  std::vector<float> reject_interference(const Ping& ping, bool& applied) const;
  void keep_reference(const Ping& ping);
  std::vector<Reference> previous_;  ///< newest first, at most two
  DetectorSettings s_;
  double gate_m(double depth_m) const;
  std::optional<double> track_m_;
  std::optional<double> candidate_m_;  ///< a bottom seen outside the gate, waiting for confirmation
  std::optional<double> last_pick_m_;  ///< the previous ping's whole-range pick (second-trace rejection)
  double same_range_m(double range_m) const;
  bool staggered(const Ping& ping) const;
  int misses_ = 0;
};

}  // namespace echotwin::core
