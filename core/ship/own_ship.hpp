#pragma once
// The own-ship state estimator (DESIGN §1, §3, §6). It fuses what the input sentences say
// (core/ship/observation.hpp) into one state in time:
//
// - Time: each sentence gets an input time t_s (UTC epoch) from its TAG c: or ZDA, else its time
//   of day on the last date seen (RMC, ZDA) or on the day nearest the receive time, else the
//   receive time shifted by the input clock's offset (input time - receive time, low-pass
//   filtered, re-synchronised on steps over 2 s).
// - Per quantity, a short history of samples from ONE source (the holder). Another source takes
//   over when it has a higher priority (scene "inputs".sources), or when the holder has been silent
//   for stale_after_s. Equal priorities: the first fresh source keeps it, so two talkers never mix
//   into a zig-zag.
// - A sample older than the last one of its track (more than 0.2 s: untimed sentences jitter by the
//   clock filter) is late or out of order (a link that delays, reorders or bursts): it is put in
//   its place by time (counted as reordered) while the track still holds that time, dropped as a
//   duplicate when the track already has a sample of that very time, and dropped as time_backwards
//   when it is older than everything the track holds. A late sentence never moves the input
//   clock: the clock follows the newest ship time (TAG c: first). A sample more than
//   max_time_jump_s away either way is counted as a time_jump and restarts the track. None of
//   these corrupts the state: the state at a time where data existed is the in-order input's.
// - state_at(t): linear interpolation between samples (angles along the shorter arc); past the
//   last sample, dead reckoning (position by SOG/COG, heading by ROT) for at most
//   max_extrapolation_s, then held; attitude is held, never extrapolated (it oscillates), and
//   ages out: past attitude_stale_after_s without a sample it reads level (0) and stale, so no
//   ping tilts its beam or shifts its transducer by a reading that may long be wrong.
//   Each quantity keeps the time of its last sample (its age is t - t_s) and a stale flag.
// - Plausibility (issue 18 item 5): implausible() names the first value of a sentence that no
//   sensor can report (the limits of the source's rule, else InputsConfig::plausibility); the
//   ingest refuses such a sentence whole.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/scene/inputs_config.hpp"
#include "core/ship/observation.hpp"
#include "core/units.hpp"

namespace echotwin::core {

template <class T>
struct Timed {
  T value{};
  double t_s = 0.0;    ///< time of the last observation behind the value (s, UTC epoch)
  bool stale = false;  ///< no observation for longer than the stale timeout at the query time
  friend bool operator==(const Timed&, const Timed&) = default;
};

struct OwnShipState {
  std::optional<Timed<GeoPoint>> position;        ///< of the position reference point (GNSS antenna)
  std::optional<Timed<double>> heading_deg;       ///< true heading
  std::optional<Timed<double>> sog_kn;            ///< speed over ground
  std::optional<Timed<double>> cog_deg;           ///< course over ground
  std::optional<Timed<double>> rot_deg_per_min;   ///< rate of turn, + to starboard
  std::optional<Timed<double>> stw_kn;            ///< speed through water
  std::optional<Timed<double>> roll_deg;          ///< + starboard down; absent = upright
  std::optional<Timed<double>> pitch_deg;         ///< + bow up
  std::optional<Timed<double>> heave_m;           ///< + up
  friend bool operator==(const OwnShipState&, const OwnShipState&) = default;
};

/// Who sent a sentence; views, valid for the call only.
struct SourceInfo {
  std::string_view sender;      ///< IP address, or empty
  std::string_view tag_source;  ///< TAG s:, or empty
  std::string_view talker;
  std::string_view sentence;    ///< decoded kind ("HDT", "PSXN23", ...)
};

struct EstimatorCounters {
  std::uint64_t sentences = 0;       ///< sentences given to observe()
  std::uint64_t observations = 0;    ///< quantity samples taken into a track
  std::uint64_t superseded = 0;      ///< samples ignored: another source holds the quantity
  std::uint64_t time_backwards = 0;  ///< samples older than their track's last one, dropped
  std::uint64_t time_jumps = 0;      ///< samples that restarted their track
  std::uint64_t reordered = 0;       ///< late samples put in their place by time
  std::uint64_t duplicates = 0;      ///< samples of a time their track already held, dropped
  std::uint64_t late_sentences = 0;  ///< sentences older than the newest ship time (the clock ignored them)
  std::array<std::uint64_t, quantity_count> per_quantity{};
};

class OwnShipTracker {
 public:
  explicit OwnShipTracker(InputsConfig config = {});

  /// The first rule of the configuration that matches the source, or nullptr.
  const SourceRule* rule_for(const SourceInfo& src) const;
  /// The plausibility limits for a source: its rule's own, else the scene-wide ones.
  const PlausibilityLimits& limits_for(const SourceInfo& src) const;
  /// Why a sentence cannot be believed ("sog 1000000 kn over 102"), or nullopt: a speed, rate of
  /// turn, attitude or heave beyond the source's limits (limits_for), a non-finite value, or a
  /// time (TAG c:, ZDA, a date) too far from the receive clock. Changes nothing.
  std::optional<std::string> implausible(const SentenceObservations& obs, double receive_t_s,
                                         const SourceInfo& src = {}) const;
  /// Gives the sentence its input time (updating the input clock) and feeds its observations,
  /// with the matching rule's signs and priority. Returns the input time given.
  double observe(const SentenceObservations& obs, const SourceInfo& src, double receive_t_s);

  // Direct feeding at a known input time, from an anonymous source of priority 0.
  void set_position(GeoPoint p, double t_s);
  void set_heading(double heading_deg, double t_s);
  void set_sog(double sog_kn, double t_s);
  void set_cog(double cog_deg, double t_s);

  /// The latest sample of every quantity, as observed (no interpolation, no stale flags).
  OwnShipState state() const;
  /// The state interpolated (or briefly extrapolated) to t_s, with stale flags.
  OwnShipState state_at(double t_s) const;
  /// Input time that corresponds to a receive (wall-clock) time.
  double input_time_of(double receive_t_s) const { return receive_t_s + clock_offset_s_.value_or(0.0); }
  /// Time of the newest sample of any quantity, or nullopt before the first.
  std::optional<double> last_t_s() const;
  /// Receive (wall or virtual) time of the latest sentence given to observe(), or nullopt.
  std::optional<double> last_receive_t_s() const { return last_receive_t_s_; }

  const EstimatorCounters& counters() const { return counters_; }
  const InputsConfig& config() const { return config_; }

 private:
  struct Sample {
    double t_s = 0.0;
    double value = 0.0;
    GeoPoint position{};
  };
  struct Track {
    static constexpr std::size_t depth = 16;
    std::array<Sample, depth> ring{};
    std::size_t count = 0;  ///< valid samples, newest at (head + depth - 1) % depth
    std::size_t head = 0;   ///< index of the oldest
    std::string holder;     ///< source key
    int priority = 0;
    const Sample& at(std::size_t i) const { return ring[(head + i) % depth]; }  // 0 = oldest
    const Sample& newest() const { return at(count - 1); }
    void push(const Sample& s);
    /// Puts a sample older than the newest in its place; false when it is older than the oldest.
    /// Sets duplicate when a sample of the same time is already held (then nothing changes).
    bool insert(const Sample& s, bool& duplicate);
  };

  double assign_time(const SentenceTime& st, double receive_t_s);
  /// timed: the sample's time is the sentence's own (TAG c:, ZDA, a time of day), exact enough to
  /// place it among its neighbours; untimed samples within 0.2 s of the newest replace it.
  void feed(Quantity q, const Sample& s, std::string_view key, int priority, bool timed = true);
  std::optional<double> value_at(Quantity q, double t_s) const;

  InputsConfig config_;
  std::array<Track, quantity_count> tracks_{};
  std::optional<double> clock_offset_s_;  ///< input time - receive time
  std::optional<double> date_epoch_s_;    ///< midnight of the last date seen
  std::optional<double> last_timed_t_s_;  ///< newest time taken from a sentence's own time
  std::optional<double> last_receive_t_s_;
  std::string key_;                       ///< scratch: source key of the sentence being fed
  EstimatorCounters counters_;
  double max_speed_kn_ = 0.0;  ///< the highest speed any source may report: dead reckoning's cap
};

}  // namespace echotwin::core
