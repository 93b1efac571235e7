#pragma once
// Ping protocol messages the echogram port speaks (DESIGN §5.5, docs/protocol.md "Echogram").
// Layouts follow bluerobotics/ping-protocol src/definitions/{common,ping1d,s500}.json; every field
// is little-endian. Each message has a value type, encode (payload bytes, no frame) and decode
// (payload bytes -> value or nullopt when the payload is too short; trailing bytes are ignored, as
// the protocol lets newer devices append fields).
//
// Ids: common 1-6, ping1d set_* 1001-1006, ping1d profile 1300, s500 profile6_t 1308, and our
// own message echotwin_ping_info 30100 in the range 30100-30199 that no Blue Robotics device
// definition uses.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/ping/frame.hpp"

namespace echotwin::protocol::ping {

namespace id {
inline constexpr std::uint16_t ack = 1;
inline constexpr std::uint16_t nack = 2;
inline constexpr std::uint16_t ascii_text = 3;
inline constexpr std::uint16_t device_information = 4;
inline constexpr std::uint16_t protocol_version = 5;
inline constexpr std::uint16_t general_request = 6;
inline constexpr std::uint16_t set_range = 1001;
inline constexpr std::uint16_t set_mode_auto = 1003;
inline constexpr std::uint16_t set_ping_interval = 1004;
inline constexpr std::uint16_t set_gain_setting = 1005;
inline constexpr std::uint16_t set_ping_enable = 1006;
// ping1d gets (1200-series), answered over UDP from the device state (server/echogram_udp.hpp).
inline constexpr std::uint16_t firmware_version = 1200;
inline constexpr std::uint16_t device_id = 1201;
inline constexpr std::uint16_t voltage_5 = 1202;
inline constexpr std::uint16_t speed_of_sound = 1203;
inline constexpr std::uint16_t range = 1204;
inline constexpr std::uint16_t mode_auto = 1205;
inline constexpr std::uint16_t ping_interval = 1206;
inline constexpr std::uint16_t gain_setting = 1207;
inline constexpr std::uint16_t transmit_duration = 1208;
inline constexpr std::uint16_t general_info = 1210;
inline constexpr std::uint16_t distance_simple = 1211;
inline constexpr std::uint16_t distance = 1212;
inline constexpr std::uint16_t processor_temperature = 1213;
inline constexpr std::uint16_t pcb_temperature = 1214;
inline constexpr std::uint16_t ping_enable = 1215;
// ping1d control: u16 id of the message to stream (1300 profile) / to stop.
inline constexpr std::uint16_t continuous_start = 1400;
inline constexpr std::uint16_t continuous_stop = 1401;
inline constexpr std::uint16_t profile = 1300;
inline constexpr std::uint16_t profile6_t = 1308;
inline constexpr std::uint16_t echotwin_ping_info = 30100;
}  // namespace id

/// The device id our daemon uses as src in what it sends.
inline constexpr std::uint8_t daemon_device_id = 1;

/// ack (1): u16 acked_id.
struct Ack { std::uint16_t acked_id = 0; friend bool operator==(const Ack&, const Ack&) = default; };
/// nack (2): u16 nacked_id, then a NUL-terminated ASCII reason.
struct Nack {
  std::uint16_t nacked_id = 0;
  std::string message;
  friend bool operator==(const Nack&, const Nack&) = default;
};
/// device_information (4): u8 device_type, device_revision, firmware major, minor, patch, reserved.
/// device_type: 0 unknown, 1 Ping Echosounder, 2 Ping360; we say 1.
struct DeviceInformation {
  std::uint8_t device_type = 1;
  std::uint8_t device_revision = 1;
  std::uint8_t firmware_version_major = 0;
  std::uint8_t firmware_version_minor = 1;
  std::uint8_t firmware_version_patch = 0;
  friend bool operator==(const DeviceInformation&, const DeviceInformation&) = default;
};
/// protocol_version (5): u8 major, minor, patch, reserved. We speak 1.0.0.
struct ProtocolVersion {
  std::uint8_t major = 1, minor = 0, patch = 0;
  friend bool operator==(const ProtocolVersion&, const ProtocolVersion&) = default;
};
/// general_request (6): u16 requested_id; the device answers with that message (or nack).
struct GeneralRequest { std::uint16_t requested_id = 0; friend bool operator==(const GeneralRequest&, const GeneralRequest&) = default; };
/// set_range (1001): u32 scan_start (mm), u32 scan_length (mm).
struct SetRange {
  std::uint32_t scan_start_mm = 0, scan_length_mm = 0;
  friend bool operator==(const SetRange&, const SetRange&) = default;
};
/// set_ping_interval (1004): u16 ping_interval (ms).
struct SetPingInterval { std::uint16_t ping_interval_ms = 0; friend bool operator==(const SetPingInterval&, const SetPingInterval&) = default; };
/// set_gain_setting (1005): u8 gain_setting (ours: 0-9).
struct SetGainSetting { std::uint8_t gain_setting = 0; friend bool operator==(const SetGainSetting&, const SetGainSetting&) = default; };
/// set_ping_enable (1006): u8 ping_enabled (0 or 1).
struct SetPingEnable { std::uint8_t ping_enabled = 0; friend bool operator==(const SetPingEnable&, const SetPingEnable&) = default; };

/// profile (1300, ping1d): u32 distance mm, u16 confidence %, u16 transmit_duration us,
/// u32 ping_number, u32 scan_start mm, u32 scan_length mm, u32 gain_setting, u16 count, u8[count].
struct Profile {
  std::uint32_t distance_mm = 0;
  std::uint16_t confidence_pct = 0;
  std::uint16_t transmit_duration_us = 0;
  std::uint32_t ping_number = 0;
  std::uint32_t scan_start_mm = 0;
  std::uint32_t scan_length_mm = 0;
  std::uint32_t gain_setting = 0;
  std::vector<std::uint8_t> profile_data;  ///< first element closest to the transducer
  friend bool operator==(const Profile&, const Profile&) = default;
};

/// profile6_t (1308, s500): u32 ping_number, start_mm, length_mm, start_ping_hz, end_ping_hz,
/// adc_sample_hz, timestamp_msec, spare2; f32 pulse_duration_sec, analog_gain, max_pwr_db,
/// min_pwr_db, this_ping_depth_m, smooth_depth_m, fspare2; u8 ping_depth_measurement_confidence,
/// gain_index, decimation, smoothed_depth_measurement_confidence; u16 num_results; u16[num_results]
/// pwr_results, each scaled linearly from min_pwr_db (0) to max_pwr_db (65535).
struct Profile6 {
  std::uint32_t ping_number = 0;
  std::uint32_t start_mm = 0;
  std::uint32_t length_mm = 0;
  std::uint32_t start_ping_hz = 0;
  std::uint32_t end_ping_hz = 0;
  std::uint32_t adc_sample_hz = 0;
  std::uint32_t timestamp_msec = 0;  ///< u32 ms: we send UTC milliseconds of the day (wraps daily)
  std::uint32_t spare2 = 0;
  float pulse_duration_sec = 0.0f;
  float analog_gain = 0.0f;
  float max_pwr_db = 0.0f;
  float min_pwr_db = 0.0f;
  float this_ping_depth_m = 0.0f;
  float smooth_depth_m = 0.0f;
  float fspare2 = 0.0f;
  std::uint8_t ping_depth_measurement_confidence = 0;
  std::uint8_t gain_index = 0;
  std::uint8_t decimation = 0;
  std::uint8_t smoothed_depth_measurement_confidence = 0;
  std::vector<std::uint16_t> pwr_results;
  friend bool operator==(const Profile6&, const Profile6&) = default;
};

/// echotwin_ping_info (30100): what the standard messages cannot carry, one per ping, sent right
/// after that ping's profile6_t.
///   u32 ping_number, u8 ship_index, u8 channel (0 low, 1 high), u8 flags, u8 reserved,
///   f64 t_s (UTC epoch s), f64 lat_deg, f64 lon_deg (NaN = no position),
///   f32 heading_deg, roll_deg, pitch_deg, heave_m, f32 frequency_hz, f32 sound_speed_mps,
///   f32 transducer_draft_m, f32 range_m, f32 shift_m, f32 depth_below_transducer_m (NaN = none),
///   u8 sediment length, sediment ASCII.
/// flags: bit 0 depth valid, bit 1 shallow alarm active, bit 2 input stale, bit 3 engine samples
/// present (0: the engine is not built in, the profile samples are empty), bit 4 the ping fell in
/// an input gap (blank).
struct PingInfo {
  std::uint32_t ping_number = 0;
  std::uint8_t ship_index = 0;
  std::uint8_t channel = 0;
  std::uint8_t flags = 0;
  double t_s = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0;
  float heading_deg = 0.0f, roll_deg = 0.0f, pitch_deg = 0.0f, heave_m = 0.0f;
  float frequency_hz = 0.0f, sound_speed_mps = 0.0f, transducer_draft_m = 0.0f;
  float range_m = 0.0f, shift_m = 0.0f, depth_below_transducer_m = 0.0f;
  std::string sediment;
  static constexpr std::uint8_t flag_depth_valid = 1, flag_shallow_alarm = 2, flag_input_stale = 4, flag_samples = 8,
                                 flag_input_gap = 16;
  bool operator==(const PingInfo& o) const;  ///< NaN-aware (NaN == NaN)
};

std::string encode(const Ack&);
std::string encode(const Nack&);
std::string encode(const DeviceInformation&);
std::string encode(const ProtocolVersion&);
std::string encode(const GeneralRequest&);
std::string encode(const SetRange&);
std::string encode(const SetPingInterval&);
std::string encode(const SetGainSetting&);
std::string encode(const SetPingEnable&);
std::string encode(const Profile&);
std::string encode(const Profile6&);
std::string encode(const PingInfo&);

std::optional<Ack> decode_ack(std::string_view payload);
std::optional<Nack> decode_nack(std::string_view payload);
std::optional<DeviceInformation> decode_device_information(std::string_view payload);
std::optional<ProtocolVersion> decode_protocol_version(std::string_view payload);
std::optional<GeneralRequest> decode_general_request(std::string_view payload);
std::optional<SetRange> decode_set_range(std::string_view payload);
std::optional<SetPingInterval> decode_set_ping_interval(std::string_view payload);
std::optional<SetGainSetting> decode_set_gain_setting(std::string_view payload);
std::optional<SetPingEnable> decode_set_ping_enable(std::string_view payload);
std::optional<Profile> decode_profile(std::string_view payload);
std::optional<Profile6> decode_profile6(std::string_view payload);
std::optional<PingInfo> decode_ping_info(std::string_view payload);

/// Ping1D's gain_setting is an index 0-6 into its receiver gains 0.6, 1.8, 5.5, 12.9, 30.2, 66.1,
/// 144 (ping1d.json, set_gain_setting); our user gain is 0-9. The two scales share their ends and
/// are spread evenly in between: index = round(gain * 6 / 9), gain = round(index * 9 / 6), so an
/// index set and read back is the same index.
std::uint8_t ping1d_gain_index(int gain_0_9);
int gain_from_ping1d_index(std::uint8_t index_0_6);
inline constexpr std::uint8_t ping1d_gain_index_max = 6;

/// Maps a level in dB onto profile6_t's u16 scale between min and max (clamped).
std::uint16_t scale_power_u16(double level_db, double min_db, double max_db);
/// Maps a level in dB onto profile's u8 scale between min and max (clamped).
std::uint8_t scale_power_u8(double level_db, double min_db, double max_db);

/// A frame as JSON text (one line, no newline): {"id":..,"name":"profile",..fields..}; unknown
/// ids give {"id":..,"name":"unknown","payload_length":..}. For `echotwin tap`.
std::string frame_to_json(const Frame& f);
std::string_view message_name(std::uint16_t message_id);

}  // namespace echotwin::protocol::ping
