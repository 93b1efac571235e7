#pragma once
// Real versus twin (issue 10): the ship's own sounder (DPT, DBT, DBS, DBK on the input) beside the
// twin's simulated sounding of the same time. Both are reduced to depth below the surface (the
// real sounder's offsets from the DPT offset field or the configured real drafts; the twin's from
// the scene's transducer draft), paired by ship time, and their residual (real - twin) drives the
// chart-discrepancy alarm (ALR 003): raised when |residual| stays above threshold_m for
// raise_after_s of ship time, cleared when it stays below clear_below_m for clear_after_s.
// No sockets: tests/unit/server_twin_test.cpp.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace echotwin::server {

/// Daemon config "ships"[i]."twin" (docs/operations.md "Shore twin of a live ship").
struct TwinConfig {
  /// A twin configuration: the ship's config has a "twin" object. Without one the input's depth
  /// sentences are not a real sounder (a bridge simulator sends its own model depth, e.g. Bridge
  /// Command's `$SDDPT,<d>,,`): they are counted in not_real and never compared or alarmed on.
  bool enabled = false;
  /// The real sounder's transducer below the waterline (m); nullopt = the scene's transducer draft.
  std::optional<double> real_transducer_draft_m;
  /// The real ship's keel below the waterline (m), for DBK; nullopt = the scene's keel draft.
  std::optional<double> real_keel_draft_m;
  /// Take a positive DPT offset (transducer to waterline) as the real draft, as IEC 61162-1 means it.
  bool use_dpt_offset = true;
  double threshold_m = 1.0;     ///< |residual| above this counts towards the alarm
  double raise_after_s = 10.0;  ///< ... for this long (ship time) raises it
  double clear_below_m = 0.5;   ///< |residual| below this counts towards clearing (hysteresis)
  double clear_after_s = 10.0;  ///< ... for this long clears it
  /// A real depth pairs with the twin soundings either side of its time when they are at most
  /// this far apart (s); pairs further apart than this break a run towards raising or clearing.
  double max_pair_gap_s = 3.0;
  /// The residual is published while its pair is at most this old (s of ship time).
  double stale_after_s = 5.0;
  /// Which depth sentences are the real sounder: each entry matches a TAG block s: (e.g.
  /// "SD0002") or a talker ("SD"); empty = every one. Keeps, e.g., a looped-back copy of the
  /// twin's own output (talker SD, s: SD0001) from being taken as the ship's.
  std::vector<std::string> real_sources;
  friend bool operator==(const TwinConfig&, const TwinConfig&) = default;
};

/// One real depth as the input carried it.
struct RealDepthReading {
  double t_s = 0.0;          ///< ship time (TAG c:, else the input clock)
  std::string kind;          ///< "DPT", "DBT", "DBS", "DBK"
  double depth_m = 0.0;      ///< the sentence's depth (m), below its reference
  std::optional<double> dpt_offset_m;  ///< DPT field 2
  std::string talker;                  ///< e.g. "SD"
  std::string tag_source;              ///< TAG block s:, or empty
};

/// A real depth beside the twin's of the same time.
struct TwinPair {
  double t_s = 0.0;
  double real_depth_below_surface_m = 0.0;
  double twin_depth_below_surface_m = 0.0;
  double residual_m = 0.0;  ///< real - twin
  friend bool operator==(const TwinPair&, const TwinPair&) = default;
};

struct TwinCounters {
  std::uint64_t real_depths = 0;   ///< real depth sentences taken
  std::uint64_t pairs = 0;         ///< paired with a twin sounding
  std::uint64_t unpaired = 0;      ///< dropped: no twin sounding (with a depth) around their time
  std::uint64_t alarms_raised = 0;
  std::uint64_t not_real = 0;      ///< depth sentences not taken: no twin configuration, or outside real_sources
};

class TwinMonitor {
 public:
  TwinMonitor(TwinConfig config, double scene_transducer_draft_m, double scene_keel_draft_m);

  /// A real depth sentence; its depth below the surface by the reconciled offsets.
  void on_real(const RealDepthReading& r);
  /// A twin sounding at ship time t_s (nullopt: the twin had no depth then).
  void on_twin(double t_s, std::optional<double> depth_below_surface_m);

  /// The real depth below the surface a reading gives, by the configuration.
  double real_below_surface_m(const RealDepthReading& r) const;

  /// The newest pair, if any.
  const std::optional<TwinPair>& last_pair() const { return last_; }
  /// The newest real depth below the surface and its ship time, paired or not.
  const std::optional<TwinPair>& last_real() const { return last_real_; }
  /// The alarm condition (hysteresis applied).
  bool discrepancy() const { return alarm_; }
  const TwinCounters& counters() const { return counters_; }
  const TwinConfig& config() const { return config_; }

 private:
  struct TwinSample {
    double t_s;
    std::optional<double> depth_m;
  };
  struct RealSample {
    double t_s;
    double depth_m;
  };
  void pair_pending();
  void step_alarm(const TwinPair& p);

  TwinConfig config_;
  double real_draft_m_;
  double real_keel_m_;
  std::deque<TwinSample> twin_;   ///< recent twin soundings, in time order
  std::deque<RealSample> real_;   ///< real depths not yet paired, in time order
  std::optional<TwinPair> last_;
  std::optional<TwinPair> last_real_;
  std::optional<double> beyond_since_t_s_;
  std::optional<double> within_since_t_s_;
  bool alarm_ = false;
  TwinCounters counters_;
};

}  // namespace echotwin::server
