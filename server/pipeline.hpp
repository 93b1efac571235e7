#pragma once
// The daemon's per-ship pipeline without sockets (DESIGN §1, §3): ping schedule -> ping input at
// the ping time -> engine (hub.ping_fn) -> sounding -> NMEA sentences, alarms, logbook rows.
// echotwind drives it on the wall clock (server/daemon.cpp, engine work on a thread pool);
// `echotwin replay` drives the very same functions on a virtual clock.
//
// Threading contract: begin_ping, finish_ping, nmea_output and logbook_row run on the thread that
// owns the Hub (the io_context thread); run_ping touches nothing of the Hub (it works on the copy in
// the job), so it may run on any thread.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/echo/ping.hpp"
#include "core/sounder/sounding.hpp"
#include "server/hub.hpp"

namespace echotwin::server {

/// The device's ping interval (s) for its range: the user's interval when set, else the two-way
/// travel time over shift + range at the device's sound speed plus 50 ms of processing, never
/// faster than max_ping_rate_hz. 20 m -> 0.5 s (120/min), 200 m -> 0.58 s, 800 m -> 2.18 s: well
/// above IMO MSC.74(69)'s 36/min (shallow) and 12/min (deep).
double ping_interval_s(const Hub& hub);

/// The ship's schedule phase, a fraction of a period in [0, 1): frac(ship_index x 0.6180339887),
/// the golden-ratio sequence, so that any number of ships spread near-evenly over the period
/// (ship 0: phase 0; ships 1, 2, 3: 0.618, 0.236, 0.854). Ship i pings at (k + phase) x its ping
/// interval and ticks its output at (k + phase) x its output period: the ships of one daemon do
/// not all ping, encode and write at one instant (docs/performance.md "Fan-out latency"). It
/// depends on the ship's index only, so a replay of ship i (`echotwin replay --ship`) and
/// `echotwind --play` run the very instants the live daemon ran.
double schedule_phase(std::size_t ship_index);

/// When the next ping is due (daemon clock). Pings fall on the ship's phase of whole multiples of
/// the ping interval ((k + schedule_phase) x interval; as the NMEA output ticks on its phase of
/// the output period), so a live daemon and a replay of what it received ping at the same instants.
/// The due time is the first such instant that is later than after_s (the instant last tried;
/// -inf before any) and at least one interval after the last ping; a schedule that has fallen
/// behind now_s by more than an interval (a starved timer) resumes at the newest instant at or
/// before now_s instead of running the missed pings.
double next_ping_due_s(const Hub& hub, double now_s, double after_s);

/// The channel settings of the device as set now (primary channel: low frequency in low and dual
/// mode, high frequency in high mode).
core::ChannelSettings channel_settings(const Hub& hub);

/// One ping's work, copied out of the Hub so that it can run on another thread.
struct PingJob {
  std::size_t ship_index = 0;
  core::PingInput input;
  core::ChannelSettings channel;
  core::Sounding chart_sounding;  ///< the chart's answer at the ping time (the depth without samples)
  core::ShipRng rng;              ///< the ship's generator, moved in and handed back in the result
  core::BottomDetector detector;  ///< the ship's bottom tracker, moved in and handed back likewise
  double alarm_depth_m = 0.0;     ///< the device's shallow-alarm depth (m below the transducer)
  // What the sounder makes of the ping before anyone sees it (report_ping), as the Hub had it at
  // the ping time: the ping's frames can then leave from the thread that ran it.
  bool in_gap = false;                 ///< the ping falls in an input gap: no depth, flagged
  SounderFaults faults;                ///< the instructor faults in force (server/faults.hpp)
  core::PictureProcessor picture;      ///< the ship's picture processor, moved in and handed back
  int interference_rejection = 0;      ///< the panel's settings (core/sounder/picture.hpp)
  int clutter = 0;
  PingFn ping_fn;
  double wall_s = 0.0;            ///< the daemon clock at the ping (for latency figures)
};

struct PingResult {
  std::size_t ship_index = 0;
  std::shared_ptr<const core::Ping> ping;
  core::Sounding sounding;
  core::ShipRng rng;
  core::BottomDetector detector;
  core::PictureProcessor picture;
  std::uint64_t fault_spikes = 0;  ///< pings the spike fault hit (0 or 1), for hub.faults.spikes
  double engine_s = 0.0;  ///< engine + detection time (s)
  double wall_s = 0.0;
  bool samples = false;   ///< the engine produced samples
};

/// The ping due at now_s (daemon clock), or nullopt: not yet due, transmission off (counted), or
/// the previous ping still running (counted). On a job, the Hub's ping number advances and its
/// generator is moved into the job until finish_ping.
std::optional<PingJob> begin_ping(Hub& hub, double now_s);
/// The engine, detection and what the sounder reports of them (report_ping) for one job. Thread-safe. With samples, the sounding's depth is
/// core/detection's leading edge on them (empty when no bottom is found); without (no engine
/// linked, or an engine that returned none), the chart's depth at the transducer.
PingResult run_ping(PingJob job);
/// What the sounder reports of a ping, on the job's copy of the Hub's state (run_ping's last step):
/// an input gap blanks and flags the sounding, the instructor faults act on it (the shallow alarm
/// follows the depth reported), and the picture processor draws the samples every display and
/// echogram stream gets (interference rejection and clutter suppression as the panel sets them).
void report_ping(PingJob& job, PingResult& result);
/// Takes a result back into the Hub: sounding, generator, counters, then its publishers (Publisher::on_ping) and ping closures.
void finish_ping(Hub& hub, PingResult result);
/// Both halves on the calling thread (replay, tests).
bool ping_now(Hub& hub, double now_s);

/// What the NMEA publishers send (config "nmea"): sentence set, rate, alarms, heartbeat.
struct NmeaOutputConfig {
  std::vector<std::string> sentences{"DPT", "DBT", "DBS", "DBK"};
  double interval_s = 1.0;      ///< 0 = the scene's device.output_interval_s
  bool alr = true;              ///< ALR on shallow depth and on input loss
  double alr_repeat_s = 30.0;   ///< an active, unacknowledged alarm is repeated this often (FE-800)
  double hbt_interval_s = 50.0; ///< HBT period (FE-800: 50 s); 0 = no HBT
  std::string talker = "SD";
};

/// The output period (s) of the ship: config "nmea".interval_s, else the scene's device.output_interval_s.
double output_period_s(const Hub& hub, const NmeaOutputConfig& config);
/// The first output tick later than after_s: (k + schedule_phase) x period on the daemon clock.
double next_output_due_s(const Hub& hub, double period_s, double after_s);

/// One output tick's sentences, each framed with CR LF.
struct NmeaBatch {
  std::vector<std::string> sentences;
  std::string joined() const;
};

/// The sentences due at now_s: the depth sentences of the latest sounding (fields empty when there
/// is no valid depth, the input is stale, or no ping ran for 3 ping intervals), ALR on an alarm's
/// change and while active every alr_repeat_s, HBT every hbt_interval_s. Updates the alarm state.
NmeaBatch nmea_output(Hub& hub, const NmeaOutputConfig& config, double now_s);
/// Seconds since the last input sentence was received (daemon clock), or nullopt before any.
std::optional<double> input_age_s(const Hub& hub, double now_s);
/// The sounding the outputs show at now_s: the latest, or a blank one when it is too old.
core::Sounding current_sounding(const Hub& hub, double now_s);

/// One row of the logbook (server/logbook.hpp) for the second at now_s.
struct LogbookRow {
  double t_s = 0.0;           ///< the second of the row on the daemon clock (s, UTC epoch)
  std::string ship_id;
  std::optional<double> lat_deg, lon_deg;
  std::optional<double> depth_below_transducer_m, depth_below_surface_m, depth_below_keel_m;
  double range_m = 0.0;
  bool shallow_alarm = false;
  bool input_alarm = false;
  std::uint64_t ping_number = 0;
  // --- issue 10: real versus twin, the link ---
  std::optional<double> real_depth_below_surface_m;  ///< the ship's own sounder (input DPT/DBT/...)
  std::optional<double> twin_residual_m;             ///< real - twin, below the surface
  bool chart_alarm = false;                          ///< ALR 003 chart discrepancy active
  std::optional<double> input_age_s;                 ///< since the last input sentence was received
  bool input_gap = false;                            ///< the row falls in an input gap
  std::optional<int> event_mark;                     ///< issue 20: the event mark made in this row's second
  std::string faults;                                ///< instructor faults in force (server/faults.hpp), "" none
  /// issue 18: set on a gap row, which the logbook writes when writing resumes after a failure
  /// (disk full): the seconds from the first row lost to this row, whose own values are absent.
  std::optional<double> gap_s;
  bool deep_alarm = false;                           ///< issue 20: ALR 004 deep water active
  bool bottom_lost_alarm = false;                    ///< issue 20: ALR 005 bottom lost active
  friend bool operator==(const LogbookRow&, const LogbookRow&) = default;
};
LogbookRow logbook_row(const Hub& hub, double now_s);

/// The echo engine of the hub's scene for its current channel settings, as a PingFn: its tables
/// are built here, once; the function may be called concurrently (EchoEngine::ping is const).
/// echotwind and `echotwin replay` both set hub.ping_fn from it.
PingFn engine_ping_fn(const Hub& hub);

}  // namespace echotwin::server
