#include "protocol/ping/messages.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace echotwin::protocol::ping {

namespace {
bool same_float(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }
}  // namespace

bool PingInfo::operator==(const PingInfo& o) const {
  return ping_number == o.ping_number && ship_index == o.ship_index && channel == o.channel && flags == o.flags &&
         same_float(t_s, o.t_s) && same_float(lat_deg, o.lat_deg) && same_float(lon_deg, o.lon_deg) &&
         same_float(heading_deg, o.heading_deg) && same_float(roll_deg, o.roll_deg) &&
         same_float(pitch_deg, o.pitch_deg) && same_float(heave_m, o.heave_m) &&
         same_float(frequency_hz, o.frequency_hz) && same_float(sound_speed_mps, o.sound_speed_mps) &&
         same_float(transducer_draft_m, o.transducer_draft_m) && same_float(range_m, o.range_m) &&
         same_float(shift_m, o.shift_m) && same_float(depth_below_transducer_m, o.depth_below_transducer_m) &&
         sediment == o.sediment;
}

std::string encode(const Ack& m) { return Writer().u16(m.acked_id).take(); }
std::string encode(const Nack& m) {
  Writer w;
  w.u16(m.nacked_id).bytes(m.message.substr(0, 200)).u8(0);
  return w.take();
}
std::string encode(const DeviceInformation& m) {
  return Writer()
      .u8(m.device_type)
      .u8(m.device_revision)
      .u8(m.firmware_version_major)
      .u8(m.firmware_version_minor)
      .u8(m.firmware_version_patch)
      .u8(0)
      .take();
}
std::string encode(const ProtocolVersion& m) { return Writer().u8(m.major).u8(m.minor).u8(m.patch).u8(0).take(); }
std::string encode(const GeneralRequest& m) { return Writer().u16(m.requested_id).take(); }
std::string encode(const SetRange& m) { return Writer().u32(m.scan_start_mm).u32(m.scan_length_mm).take(); }
std::string encode(const SetPingInterval& m) { return Writer().u16(m.ping_interval_ms).take(); }
std::string encode(const SetGainSetting& m) { return Writer().u8(m.gain_setting).take(); }
std::string encode(const SetPingEnable& m) { return Writer().u8(m.ping_enabled).take(); }

std::string encode(const Profile& m) {
  Writer w;
  w.u32(m.distance_mm).u16(m.confidence_pct).u16(m.transmit_duration_us).u32(m.ping_number);
  w.u32(m.scan_start_mm).u32(m.scan_length_mm).u32(m.gain_setting);
  const auto n = std::min<std::size_t>(m.profile_data.size(), 65535);
  w.u16(static_cast<std::uint16_t>(n));
  w.bytes(std::string_view(reinterpret_cast<const char*>(m.profile_data.data()), n));
  return w.take();
}

std::string encode(const Profile6& m) {
  Writer w;
  w.u32(m.ping_number).u32(m.start_mm).u32(m.length_mm).u32(m.start_ping_hz).u32(m.end_ping_hz);
  w.u32(m.adc_sample_hz).u32(m.timestamp_msec).u32(m.spare2);
  w.f32(m.pulse_duration_sec).f32(m.analog_gain).f32(m.max_pwr_db).f32(m.min_pwr_db);
  w.f32(m.this_ping_depth_m).f32(m.smooth_depth_m).f32(m.fspare2);
  w.u8(m.ping_depth_measurement_confidence).u8(m.gain_index).u8(m.decimation).u8(m.smoothed_depth_measurement_confidence);
  // 54 bytes of header so far; the u16 samples must fit the u16 payload length.
  const auto n = std::min<std::size_t>(m.pwr_results.size(), (max_payload_size - 56) / 2);
  w.u16(static_cast<std::uint16_t>(n));
  for (std::size_t i = 0; i < n; ++i) w.u16(m.pwr_results[i]);
  return w.take();
}

std::string encode(const PingInfo& m) {
  Writer w;
  w.u32(m.ping_number).u8(m.ship_index).u8(m.channel).u8(m.flags).u8(0);
  w.f64(m.t_s).f64(m.lat_deg).f64(m.lon_deg);
  w.f32(m.heading_deg).f32(m.roll_deg).f32(m.pitch_deg).f32(m.heave_m);
  w.f32(m.frequency_hz).f32(m.sound_speed_mps).f32(m.transducer_draft_m);
  w.f32(m.range_m).f32(m.shift_m).f32(m.depth_below_transducer_m);
  const auto n = std::min<std::size_t>(m.sediment.size(), 255);
  w.u8(static_cast<std::uint8_t>(n)).bytes(std::string_view(m.sediment).substr(0, n));
  return w.take();
}

std::optional<Ack> decode_ack(std::string_view p) {
  Reader r(p);
  auto v = r.u16();
  if (!v) return std::nullopt;
  return Ack{*v};
}
std::optional<Nack> decode_nack(std::string_view p) {
  Reader r(p);
  auto v = r.u16();
  if (!v) return std::nullopt;
  auto rest = r.rest();
  return Nack{*v, std::string(rest.substr(0, rest.find('\0')))};
}
std::optional<DeviceInformation> decode_device_information(std::string_view p) {
  Reader r(p);
  auto a = r.u8(), b = r.u8(), c = r.u8(), d = r.u8(), e = r.u8();
  if (!e) return std::nullopt;
  return DeviceInformation{*a, *b, *c, *d, *e};
}
std::optional<ProtocolVersion> decode_protocol_version(std::string_view p) {
  Reader r(p);
  auto a = r.u8(), b = r.u8(), c = r.u8();
  if (!c) return std::nullopt;
  return ProtocolVersion{*a, *b, *c};
}
std::optional<GeneralRequest> decode_general_request(std::string_view p) {
  Reader r(p);
  auto v = r.u16();
  if (!v) return std::nullopt;
  return GeneralRequest{*v};
}
std::optional<SetRange> decode_set_range(std::string_view p) {
  Reader r(p);
  auto a = r.u32(), b = r.u32();
  if (!b) return std::nullopt;
  return SetRange{*a, *b};
}
std::optional<SetPingInterval> decode_set_ping_interval(std::string_view p) {
  Reader r(p);
  auto v = r.u16();
  if (!v) return std::nullopt;
  return SetPingInterval{*v};
}
std::optional<SetGainSetting> decode_set_gain_setting(std::string_view p) {
  Reader r(p);
  auto v = r.u8();
  if (!v) return std::nullopt;
  return SetGainSetting{*v};
}
std::optional<SetPingEnable> decode_set_ping_enable(std::string_view p) {
  Reader r(p);
  auto v = r.u8();
  if (!v) return std::nullopt;
  return SetPingEnable{*v};
}

std::optional<Profile> decode_profile(std::string_view p) {
  Reader r(p);
  Profile m;
  auto distance = r.u32();
  auto confidence = r.u16();
  auto duration = r.u16();
  auto number = r.u32();
  auto start = r.u32();
  auto length = r.u32();
  auto gain = r.u32();
  auto n = r.u16();
  if (!n) return std::nullopt;
  auto data = r.bytes(*n);
  if (!data) return std::nullopt;
  m.distance_mm = *distance;
  m.confidence_pct = *confidence;
  m.transmit_duration_us = *duration;
  m.ping_number = *number;
  m.scan_start_mm = *start;
  m.scan_length_mm = *length;
  m.gain_setting = *gain;
  m.profile_data.assign(data->begin(), data->end());
  return m;
}

std::optional<Profile6> decode_profile6(std::string_view p) {
  Reader r(p);
  Profile6 m;
  std::optional<std::uint32_t> u[8];
  for (auto& x : u) x = r.u32();
  std::optional<float> f[7];
  for (auto& x : f) x = r.f32();
  std::optional<std::uint8_t> b[4];
  for (auto& x : b) x = r.u8();
  auto n = r.u16();
  if (!n) return std::nullopt;
  m.ping_number = *u[0];
  m.start_mm = *u[1];
  m.length_mm = *u[2];
  m.start_ping_hz = *u[3];
  m.end_ping_hz = *u[4];
  m.adc_sample_hz = *u[5];
  m.timestamp_msec = *u[6];
  m.spare2 = *u[7];
  m.pulse_duration_sec = *f[0];
  m.analog_gain = *f[1];
  m.max_pwr_db = *f[2];
  m.min_pwr_db = *f[3];
  m.this_ping_depth_m = *f[4];
  m.smooth_depth_m = *f[5];
  m.fspare2 = *f[6];
  m.ping_depth_measurement_confidence = *b[0];
  m.gain_index = *b[1];
  m.decimation = *b[2];
  m.smoothed_depth_measurement_confidence = *b[3];
  m.pwr_results.reserve(*n);
  for (std::size_t i = 0; i < *n; ++i) {
    auto v = r.u16();
    if (!v) return std::nullopt;
    m.pwr_results.push_back(*v);
  }
  return m;
}

std::optional<PingInfo> decode_ping_info(std::string_view p) {
  Reader r(p);
  PingInfo m;
  auto number = r.u32();
  auto ship = r.u8();
  auto channel = r.u8();
  auto flags = r.u8();
  auto reserved = r.u8();
  auto t = r.f64(), lat = r.f64(), lon = r.f64();
  std::optional<float> f[10];
  for (auto& x : f) x = r.f32();
  auto n = r.u8();
  if (!n || !reserved) return std::nullopt;
  auto sed = r.bytes(*n);
  if (!sed) return std::nullopt;
  m.ping_number = *number;
  m.ship_index = *ship;
  m.channel = *channel;
  m.flags = *flags;
  m.t_s = *t;
  m.lat_deg = *lat;
  m.lon_deg = *lon;
  m.heading_deg = *f[0];
  m.roll_deg = *f[1];
  m.pitch_deg = *f[2];
  m.heave_m = *f[3];
  m.frequency_hz = *f[4];
  m.sound_speed_mps = *f[5];
  m.transducer_draft_m = *f[6];
  m.range_m = *f[7];
  m.shift_m = *f[8];
  m.depth_below_transducer_m = *f[9];
  m.sediment = std::string(*sed);
  return m;
}

std::uint16_t scale_power_u16(double level_db, double min_db, double max_db) {
  if (!(max_db > min_db) || !std::isfinite(level_db)) return 0;
  const double x = (level_db - min_db) / (max_db - min_db);
  return static_cast<std::uint16_t>(std::lround(std::clamp(x, 0.0, 1.0) * 65535.0));
}
std::uint8_t scale_power_u8(double level_db, double min_db, double max_db) {
  if (!(max_db > min_db) || !std::isfinite(level_db)) return 0;
  const double x = (level_db - min_db) / (max_db - min_db);
  return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0));
}

std::uint8_t ping1d_gain_index(int gain_0_9) {
  const int g = std::clamp(gain_0_9, 0, 9);
  return static_cast<std::uint8_t>((g * 6 + 4) / 9);  // round(g * 6 / 9), halves up
}

int gain_from_ping1d_index(std::uint8_t index_0_6) {
  const int i = std::min<int>(index_0_6, ping1d_gain_index_max);
  return (i * 9 + 3) / 6;  // round(i * 9 / 6), halves up
}

std::string_view message_name(std::uint16_t message_id) {
  switch (message_id) {
    case id::ack: return "ack";
    case id::nack: return "nack";
    case id::ascii_text: return "ascii_text";
    case id::device_information: return "device_information";
    case id::protocol_version: return "protocol_version";
    case id::general_request: return "general_request";
    case id::set_range: return "set_range";
    case id::set_mode_auto: return "set_mode_auto";
    case id::set_ping_interval: return "set_ping_interval";
    case id::set_gain_setting: return "set_gain_setting";
    case id::set_ping_enable: return "set_ping_enable";
    case id::firmware_version: return "firmware_version";
    case id::device_id: return "device_id";
    case id::voltage_5: return "voltage_5";
    case id::speed_of_sound: return "speed_of_sound";
    case id::range: return "range";
    case id::mode_auto: return "mode_auto";
    case id::ping_interval: return "ping_interval";
    case id::gain_setting: return "gain_setting";
    case id::transmit_duration: return "transmit_duration";
    case id::general_info: return "general_info";
    case id::distance_simple: return "distance_simple";
    case id::distance: return "distance";
    case id::processor_temperature: return "processor_temperature";
    case id::pcb_temperature: return "pcb_temperature";
    case id::ping_enable: return "ping_enable";
    case id::continuous_start: return "continuous_start";
    case id::continuous_stop: return "continuous_stop";
    case id::profile: return "profile";
    case id::profile6_t: return "profile6_t";
    case id::echotwin_ping_info: return "echotwin_ping_info";
  }
  return "unknown";
}

namespace {

class Json {
 public:
  explicit Json(const Frame& f) {
    s_ = "{\"id\":" + std::to_string(f.message_id) + ",\"name\":\"" + std::string(message_name(f.message_id)) +
         "\",\"src\":" + std::to_string(f.src_device_id) + ",\"dst\":" + std::to_string(f.dst_device_id);
  }
  Json& num(const char* k, double v) {
    s_ += ",\"";
    s_ += k;
    s_ += "\":";
    if (!std::isfinite(v)) {
      s_ += "null";
    } else {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.10g", v);
      s_ += buf;
    }
    return *this;
  }
  Json& str(const char* k, std::string_view v) {
    s_ += ",\"";
    s_ += k;
    s_ += "\":\"";
    for (char c : v) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        s_ += '\\';
        s_ += c;
      } else if (u < 0x20 || u >= 0x7f) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", u);
        s_ += buf;
      } else {
        s_ += c;
      }
    }
    s_ += '"';
    return *this;
  }
  template <class V>
  Json& arr(const char* k, const V& v) {
    s_ += ",\"";
    s_ += k;
    s_ += "\":[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) s_ += ',';
      s_ += std::to_string(v[i]);
    }
    s_ += ']';
    return *this;
  }
  std::string done() { return s_ + "}"; }

 private:
  std::string s_;
};

}  // namespace

std::string frame_to_json(const Frame& f) {
  Json j(f);
  const std::string_view p = f.payload;
  auto bad = [&] { return j.str("error", "payload too short").num("payload_length", static_cast<double>(p.size())).done(); };
  switch (f.message_id) {
    case id::ack: { auto m = decode_ack(p); return m ? j.num("acked_id", m->acked_id).done() : bad(); }
    case id::nack: { auto m = decode_nack(p); return m ? j.num("nacked_id", m->nacked_id).str("message", m->message).done() : bad(); }
    case id::ascii_text: return j.str("text", p.substr(0, p.find('\0'))).done();
    case id::device_information: {
      auto m = decode_device_information(p);
      return m ? j.num("device_type", m->device_type).num("device_revision", m->device_revision)
                     .num("firmware_version_major", m->firmware_version_major)
                     .num("firmware_version_minor", m->firmware_version_minor)
                     .num("firmware_version_patch", m->firmware_version_patch).done()
               : bad();
    }
    case id::protocol_version: {
      auto m = decode_protocol_version(p);
      return m ? j.num("version_major", m->major).num("version_minor", m->minor).num("version_patch", m->patch).done() : bad();
    }
    case id::general_request: { auto m = decode_general_request(p); return m ? j.num("requested_id", m->requested_id).done() : bad(); }
    case id::set_range: { auto m = decode_set_range(p); return m ? j.num("scan_start_mm", m->scan_start_mm).num("scan_length_mm", m->scan_length_mm).done() : bad(); }
    case id::set_ping_interval: { auto m = decode_set_ping_interval(p); return m ? j.num("ping_interval_ms", m->ping_interval_ms).done() : bad(); }
    case id::set_gain_setting: { auto m = decode_set_gain_setting(p); return m ? j.num("gain_setting", m->gain_setting).done() : bad(); }
    case id::set_ping_enable: { auto m = decode_set_ping_enable(p); return m ? j.num("ping_enabled", m->ping_enabled).done() : bad(); }
    case id::profile: {
      auto m = decode_profile(p);
      if (!m) return bad();
      return j.num("distance_mm", m->distance_mm).num("confidence_pct", m->confidence_pct)
          .num("transmit_duration_us", m->transmit_duration_us).num("ping_number", m->ping_number)
          .num("scan_start_mm", m->scan_start_mm).num("scan_length_mm", m->scan_length_mm)
          .num("gain_setting", m->gain_setting).arr("profile_data", m->profile_data).done();
    }
    case id::profile6_t: {
      auto m = decode_profile6(p);
      if (!m) return bad();
      return j.num("ping_number", m->ping_number).num("start_mm", m->start_mm).num("length_mm", m->length_mm)
          .num("start_ping_hz", m->start_ping_hz).num("end_ping_hz", m->end_ping_hz)
          .num("adc_sample_hz", m->adc_sample_hz).num("timestamp_msec", m->timestamp_msec)
          .num("pulse_duration_sec", m->pulse_duration_sec).num("analog_gain", m->analog_gain)
          .num("max_pwr_db", m->max_pwr_db).num("min_pwr_db", m->min_pwr_db)
          .num("this_ping_depth_m", m->this_ping_depth_m).num("smooth_depth_m", m->smooth_depth_m)
          .num("ping_depth_measurement_confidence", m->ping_depth_measurement_confidence)
          .num("gain_index", m->gain_index).num("decimation", m->decimation)
          .num("smoothed_depth_measurement_confidence", m->smoothed_depth_measurement_confidence)
          .arr("pwr_results", m->pwr_results).done();
    }
    case id::echotwin_ping_info: {
      auto m = decode_ping_info(p);
      if (!m) return bad();
      return j.num("ping_number", m->ping_number).num("ship_index", m->ship_index).num("channel", m->channel)
          .num("flags", m->flags).num("t_s", m->t_s).num("lat_deg", m->lat_deg).num("lon_deg", m->lon_deg)
          .num("heading_deg", m->heading_deg).num("roll_deg", m->roll_deg).num("pitch_deg", m->pitch_deg)
          .num("heave_m", m->heave_m).num("frequency_hz", m->frequency_hz).num("sound_speed_mps", m->sound_speed_mps)
          .num("transducer_draft_m", m->transducer_draft_m).num("range_m", m->range_m).num("shift_m", m->shift_m)
          .num("depth_below_transducer_m", m->depth_below_transducer_m).str("sediment", m->sediment).done();
    }
  }
  return j.num("payload_length", static_cast<double>(p.size())).done();
}

}  // namespace echotwin::protocol::ping
