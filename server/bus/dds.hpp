#pragma once
// A thin RAII layer over Eclipse Cyclone DDS's C API (Debian 12 has no cyclonedds-cxx) for the
// echotwin bus topics of protocol/bus/echotwin_bus.idl (docs/protocol.md "DDS bus"). No Asio
// here: the daemon adapter (server/bus/adapter.hpp), the CLI (`echotwin bus`) and the bench share it.
//
// Threading: Cyclone entities are thread-safe; a Participant is used from one thread at a time by
// its owner, and listeners run on Cyclone's own threads.

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <dds/dds.h>
#include <nlohmann/json.hpp>

#include "echotwin_bus.h"

namespace echotwin::bus {

inline constexpr double not_given = std::numeric_limits<double>::quiet_NaN();

/// Where the bus runs: a DDS domain and a partition per exercise.
struct BusConfig {
  std::uint32_t domain = 0;
  std::string partition = "echotwin";  ///< one per exercise; "" = the default partition
};

enum class Topic { own_ship_state, sounding, echogram_line, device_settings, alarm, instructor_command, command_result };
inline constexpr int topic_count = 7;

/// "echotwin/Sounding", ...
const char* topic_name(Topic t);
/// "sounding", ... (the "topic" field of `echotwin bus tap`'s JSON lines)
const char* topic_short_name(Topic t);

/// Echogram lines per instance kept by writers and readers (best-effort, KEEP_LAST this).
inline constexpr int echogram_history = 4;

/// Thrown when Cyclone refuses to create an entity (names the call and Cyclone's message).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One DDS participant on the configured domain, with a publisher and a subscriber on the
/// configured partition and one topic entity per Topic (created on first use). Deleting it deletes
/// every writer, reader and listener it made.
class Participant {
 public:
  explicit Participant(const BusConfig& config);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// A writer with the topic's QoS (docs/protocol.md "DDS bus").
  dds_entity_t writer(Topic t);
  /// A reader with the topic's QoS; the listener (may be null) is attached to the reader.
  dds_entity_t reader(Topic t, const dds_listener_t* listener = nullptr);
  dds_entity_t handle() const { return participant_; }

 private:
  dds_entity_t topic(Topic t);
  dds_entity_t participant_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t subscriber_ = 0;
  dds_entity_t topics_[topic_count] = {};
};

/// The QoS of a topic's writers and readers: soundings, settings, alarms reliable + KEEP_LAST 1 +
/// TRANSIENT_LOCAL (late joiners get the latest); echogram lines best-effort KEEP_LAST 4; own-ship
/// state best-effort KEEP_LAST 1; commands and results reliable KEEP_LAST 16. Caller deletes.
dds_qos_t* topic_qos(Topic t);

/// Takes every available sample of a reader (loaned, returned before the call ends) and calls f
/// with each valid one. Returns how many valid samples there were.
template <class T, class F>
int take_each(dds_entity_t reader, F&& f) {
  constexpr int batch = 64;
  int total = 0;
  for (;;) {
    void* buf[batch] = {};
    dds_sample_info_t info[batch];
    const dds_return_t n = dds_take(reader, buf, info, batch, batch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      f(*static_cast<const T*>(buf[i]), info[i]);
      ++total;
    }
    dds_return_loan(reader, buf, n);
    if (n < batch) break;
  }
  return total;
}

/// A writable view for a C struct's string field: Cyclone serialises on dds_write and never frees
/// what it is given, so pointing into a std::string that outlives the call is safe.
inline char* cstr(const std::string& s) { return const_cast<char*>(s.c_str()); }

/// Number or null (NaN is "not given" on the bus; JSON has no NaN).
inline nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// JSON of each sample, as `echotwin bus tap` prints it (without the "topic" field).
nlohmann::json to_json(const echotwin_bus_OwnShipState& s);
nlohmann::json to_json(const echotwin_bus_Sounding& s);
/// Echogram samples are summarised (count, and the index of the strongest sample) unless
/// with_samples is set.
nlohmann::json to_json(const echotwin_bus_EchogramLine& s, bool with_samples = false);
nlohmann::json to_json(const echotwin_bus_DeviceSettings& s);
nlohmann::json to_json(const echotwin_bus_Alarm& s);
nlohmann::json to_json(const echotwin_bus_InstructorCommand& s);
nlohmann::json to_json(const echotwin_bus_CommandResult& s);

/// An own-ship state with every field "not given", for the caller to fill.
struct OwnShipValue {
  std::string ship_id;
  std::string source_id;
  double t_s = not_given, lat_deg = not_given, lon_deg = not_given, heading_deg = not_given, sog_kn = not_given,
         cog_deg = not_given, rot_deg_per_min = not_given, stw_kn = not_given, roll_deg = not_given,
         pitch_deg = not_given, heave_m = not_given;
};
/// Writes it; with a token (the daemons' control token), signed (server/bus/auth.hpp sign_state).
dds_return_t write_own_ship(dds_entity_t writer, const OwnShipValue& v, std::string_view token = {});
/// A state's numbers in the order auth.hpp signs them.
std::array<double, 11> state_fields(const echotwin_bus_OwnShipState& s);

}  // namespace echotwin::bus
