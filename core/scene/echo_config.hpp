#pragma once
// The scene's echo keys (DESIGN §5.7), read strictly (unknown keys are errors naming the file and
// the JSON pointer):
//
//   "fidelity": "L1",                         L0 | L1 | L2 | L3
//   "water": {"temperature_c": 10, "salinity_psu": 35, "ph": 8, "sound_speed_mps": 1490,
//             "wind_speed_mps": 5},
//   "phenomena": {
//     "default_sediment": "medium-sand", "gain_step_db": 3, "side_lobe_floor_db": -60, "transducer_q": 15, "receiver_bandwidth_hz": 0,
//     "seabed_relief_scale": 1,
//     "noise": {"self_noise_db": 40, "self_noise_per_kn_db": 0.5},
//     "multiples": {"count": 2, "surface_reflection": 0.95},
//     "backscatter": {"reflection": 0.37, "rms_slope": 0.15, "lambert_db": -27},   (replaces Jackson)
//     "coherent": {"scatterers_per_ping": 20000},                                     (L3)
//     "speckle": {"k_distributed": false, "k_shape": 4},                              (L2)
//     "layers": [{"depth_m": 15, "thickness_m": 6, "sv_db": -55,
//                 "wave_amplitude_m": 0, "wave_period_s": 300}],
//     "fish": {"density_per_m3": 1e-4, "min_depth_m": 10, "max_depth_m": 60, "length_cm": 30,
//              "length_std_cm": 5, "schools": [{"centre": [lat, lon], "depth_m": 30,
//              "radius_m": 15, "height_m": 8, "count": 500, "ts_db": -40}]},
//     "bubbles": {"surface_sv_db": -50, "reference_wind_mps": 10, "e_folding_depth_m": 3,
//                 "dropout_probability": 0.05, "reference_speed_kn": 15, "dropout_loss_db": 25,
//                 "dropout_mean_pings": 3},
//     "interference": {"interval_s": 0.5, "phase_s": 0, "jitter_s": 0, "level_db": 30,
//                      "pulse_length_s": 0.001},
//     "point_targets": {"ts_db": 0, "default_height_m": 5, "radius_m": 10},
//     "receiver": {"tvg_max_db": 120, "ceiling_db": 20},
//     "channels": [{"frequency_hz": 50000, "beam_width_deg": 30, "transmit_power_w": 1000,
//                   "efficiency": 0.5}]                 (a listed frequency replaces its default)
//   }
//
// A phenomenon that is absent is not computed. L2-only phenomena are ignored at L1 (the tradeoff
// command runs one scene at every level).

#include "core/echo/echo_config.hpp"

namespace echotwin::core {

class JsonReader;
/// Reads "fidelity", "water" and "phenomena" from the scene's top-level object.
EchoConfig parse_echo_config(JsonReader& scene_reader);
/// Reads an "interference" object; keys not given keep base's values.
InterferenceConfig parse_interference(JsonReader& reader, InterferenceConfig base);

}  // namespace echotwin::core
