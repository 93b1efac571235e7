#pragma once
// The trade table's second reference (docs/performance.md "Trade-off table"): each fidelity level
// against the real EK60 38 kHz recording (tests/data/echo/ek60_hac2015_38k_stats.json, derived by
// scripts/echo_calibration.py), not only against L3. The engine draws the recording's sounder and
// seabed (38 kHz, 12.5 deg, 0.512 ms, c 1522.1 m/s, medium sand 66.2 m below a 5 m transducer,
// underway with heave, roll and pitch; docs/model.md "Echo engine calibration") and measures what
// the recording's statistics measure, with the same definitions: the bottom echo's -10 dB thickness
// about its peak and the peak's distance below the EK60's own pick (its -50 dB backstep), and the
// speckle of a diffuse layer (Sv -68 dB at 30-55 m, 200 places 20 m apart). The bottom echo's
// absolute level is not compared: the recording's calibration constants are not in the statistics.

#include <string>

#include "core/echo/echo_config.hpp"

namespace echotwin::core {

/// What the recording's statistics file holds (the fields compared).
struct RecordingStats {
  double thickness_10db_median_m = 0.0;
  double thickness_10db_q25_m = 0.0;
  double thickness_10db_q75_m = 0.0;
  double peak_below_pick_median_m = 0.0;
  double speckle_std_db = 0.0;
};

/// Reads the statistics JSON (scripts/echo_calibration.py's output). Throws std::runtime_error
/// naming the file and the key on a missing file or field.
RecordingStats load_recording_stats(const std::string& path);

/// One level's statistics in the recording's sounder scene.
struct RecordingMeasure {
  double thickness_10db_median_m = 0.0;   ///< median over the pings with a pick
  double peak_below_pick_median_m = 0.0;
  double layer_speckle_std_db = 0.0;      ///< NaN at L1 (layers are an L2 phenomenon; L1 has no speckle)
  double layer_mean_re_sv_db = 0.0;       ///< the layer's mean displayed level less its Sv; NaN at L1
  int picks = 0;
};

/// Measures level `fidelity` (L1-L3) in the recording's sounder scene: bottom_pings pings for the
/// echo shape, layer_pings places for the layer's speckle.
RecordingMeasure measure_in_recording_scene(Fidelity fidelity, int bottom_pings, int layer_pings);

}  // namespace echotwin::core
