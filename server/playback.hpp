#pragma once
// echotwind --play FILE: a recording (echotwin record, or a plain NMEA log) as the daemon's input,
// in place of its UDP sockets, at real time, N times real time or as fast as possible, with pause
// and seek from the HTTP API (/api/playback) and the console (docs/operations.md "Playing a
// recording in the daemon"). The events are RecordPlayer's (server/replay.hpp), the very schedule
// `echotwin replay` runs, so the daemon's output over a recording is the replay's, byte for byte,
// at any speed; this class only paces them on the io_context's timer and serves the controls.
//
// Runs on the io_context thread. Pings run there too (ping_now), one at a time: a paced, seekable
// clock cannot let an engine thread finish a ping after the clock has moved on.

#include <chrono>
#include <cstdint>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "server/hub.hpp"
#include "server/replay.hpp"

namespace echotwin::server {

/// The limits of a speed a user may set (times real time).
inline constexpr double playback_min_speed = 0.01;
inline constexpr double playback_max_speed = 10000.0;

class Playback final : public PlaybackControl {
 public:
  Playback(boost::asio::io_context& io, RecordPlayer player, PlaybackOptions options);
  void start();
  void stop();

  double now_s() const override;
  nlohmann::json status() const override;
  ControlOutcome control(const nlohmann::json& request) override;

 private:
  using clock = std::chrono::steady_clock;
  void run();
  void arm();
  void anchor(double virtual_s);
  double virtual_at(clock::time_point t) const;

  boost::asio::io_context& io_;
  boost::asio::steady_timer timer_;
  RecordPlayer player_;
  PlaybackOptions options_;
  bool paused_ = false;
  bool stopped_ = false;
  bool announced_end_ = false;
  clock::time_point anchor_wall_{};
  double anchor_virtual_s_ = 0.0;
  std::uint64_t generation_ = 0;  ///< bumped on every control: stale timer and post callbacks do nothing
  std::uint64_t seeks_ = 0;
};

}  // namespace echotwin::server
