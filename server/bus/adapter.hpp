#pragma once
// The daemon's DDS bus adapter (DESIGN §7, docs/protocol.md "DDS bus", docs/operations.md "DDS
// bus and deployment"). Optional: built only with Cyclone DDS (CMake ECHOTWIN_WITH_DDS) and
// started only with --bus-domain / --bus-partition; without it the daemon is unchanged.
//
// For every ship of the daemon it publishes, keyed by ship id and sensor id, each ping's sounding
// and echogram line, the device settings and alarm changes (each ship is a Publisher of its hub,
// server/publisher.hpp). It feeds own-ship states from the bus into the ship's estimator as one more
// input source (signed with the control token when the ship has one; refused ones counted as input
// rejected for source_not_allowed), and applies instructor commands signed with the control token (server/bus/auth.hpp),
// answering each on echotwin/CommandResult; unsigned ones are refused and counted.
//
// Threading: every Hub access runs on the io_context thread. Cyclone's listener threads only post
// "data available" to it.

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

// Boost 1.74 awaitable.hpp uses std::exchange without <utility> under C++20 (g++ 12).
#include <utility>

#include <boost/asio/io_context.hpp>
#include <nlohmann/json.hpp>

#include "server/bus/dds.hpp"
#include "server/hub.hpp"

namespace echotwin::server::bus {

struct BusOptions {
  echotwin::bus::BusConfig bus;
  std::string sensor_id = "ES1";  ///< the sounder's id on the bus (key beside ship_id)
};

struct BusCounters {
  std::uint64_t soundings = 0;        ///< samples written, summed over ships
  std::uint64_t echogram_lines = 0;
  std::uint64_t settings = 0;
  std::uint64_t alarms = 0;
  std::uint64_t states_taken = 0;     ///< own-ship states fed to an estimator
  std::uint64_t states_other_ship = 0;  ///< own-ship states for a ship this daemon does not run
  std::uint64_t states_refused = 0;   ///< own-ship states refused: a token is set and they are not signed with it
  std::uint64_t commands = 0;         ///< (command, ship) pairs applied
  std::uint64_t command_repeats = 0;  ///< repeats answered again, not applied
  std::uint64_t commands_refused = 0; ///< (command, ship) pairs refused: unsigned or wrongly signed
  std::uint64_t write_errors = 0;
};

/// The outcome of an instructor command on one ship.
struct CommandOutcome {
  bool ok = false;
  std::string error;
  std::string note;
};

/// Applies one instructor command (docs/protocol.md "DDS bus") to a ship. Call on the io thread.
CommandOutcome apply_instructor_command(Hub& hub, const std::string& command, const nlohmann::json& args);

/// The echogram line of a ping: samples scaled from [min_db, max_db] to 0..255.
struct EchogramBytes {
  float min_db = 0.0f, max_db = 0.0f;
  std::vector<std::uint8_t> samples;
};
EchogramBytes echogram_bytes(const std::vector<float>& samples_db);

class BusAdapter {
 public:
  /// Joins the bus and registers on every hub of the fleet. Throws echotwin::bus::DdsError.
  BusAdapter(boost::asio::io_context& io, const Fleet& fleet, const BusOptions& options);
  ~BusAdapter();
  BusAdapter(const BusAdapter&) = delete;
  BusAdapter& operator=(const BusAdapter&) = delete;

  const BusCounters& counters() const { return counters_; }

 private:
  struct AlarmSeen {
    bool active = false, acknowledged = false, published = false;
  };
  /// One ship on the bus: the publisher of its soundings, echogram lines, settings and alarms.
  struct ShipBus final : Publisher {
    ShipBus(BusAdapter& b, Hub& h) : bus(b), hub(&h) {}
    void on_ping(const std::shared_ptr<const core::Ping>& p, const core::Sounding& snd) override { bus.on_ping(*this, p, snd); }
    void on_settings(const nlohmann::json& settings) override {
      bus.publish_settings(*this, settings);
      bus.publish_alarms(*this, false);
    }
    BusAdapter& bus;
    Hub* hub = nullptr;
    AlarmSeen shallow, input_lost, deep, bottom_lost;
    /// The last commands answered: a sender repeats a command until every ship has answered, so a
    /// repeat is answered again from here and never applied twice.
    std::deque<std::pair<std::uint64_t, CommandOutcome>> answered;
    double last_refusal_log_s = -1e300;
  };

  void on_ping(ShipBus& s, const std::shared_ptr<const core::Ping>& ping, const core::Sounding& sounding);
  void publish_settings(ShipBus& s, const nlohmann::json& settings);
  void publish_alarms(ShipBus& s, bool force);
  void drain();  // io thread: takes every reader's samples
  void note_write(dds_return_t rc);

  boost::asio::io_context& io_;
  BusOptions options_;
  std::unique_ptr<echotwin::bus::Participant> participant_;
  std::vector<std::unique_ptr<ShipBus>> ships_;
  dds_entity_t sounding_writer_ = 0, echogram_writer_ = 0, settings_writer_ = 0, alarm_writer_ = 0,
               result_writer_ = 0;
  dds_entity_t state_reader_ = 0, command_reader_ = 0;
  dds_listener_t* listener_ = nullptr;
  std::shared_ptr<bool> alive_;           ///< false once destroyed: posted drains outlive us
  PublisherLifetime lifetime_;            ///< the ships' registrations in their hubs' publishers
  std::atomic<bool> drain_posted_{false};  ///< coalesces listener wake-ups into one drain
  BusCounters counters_;
};

}  // namespace echotwin::server::bus
