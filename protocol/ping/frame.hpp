#pragma once
// Blue Robotics Ping protocol framing (DESIGN §5.5, reference/nmea-interfaces.md §4.1;
// github.com/bluerobotics/ping-protocol docs/index.md). Little-endian throughout:
//
//   offset  size  field
//   0       2     'B' 'R'
//   2       2     payload_length (u16, bytes of payload only)
//   4       2     message_id (u16)
//   6       1     src_device_id (u8)
//   7       1     dst_device_id (u8)
//   8       n     payload
//   8+n     2     checksum (u16): sum of bytes 0 .. 7+n, modulo 65536
//
// Pure functions, no sockets: the daemon's echogram publisher, `echotwin tap` and the fuzz target
// share them. Decoding never throws; a bad frame is an error value and the decoder resynchronises
// on the next 'B' 'R'.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace echotwin::protocol::ping {

inline constexpr std::size_t header_size = 8;
inline constexpr std::size_t checksum_size = 2;
inline constexpr std::size_t max_payload_size = 65535;

struct Frame {
  std::uint16_t message_id = 0;
  std::uint8_t src_device_id = 0;
  std::uint8_t dst_device_id = 0;
  std::string payload;  ///< raw payload bytes
  friend bool operator==(const Frame&, const Frame&) = default;
};

/// The checksum of a frame: the sum of the bytes, modulo 65536.
std::uint16_t checksum(std::string_view bytes);

/// One framed message. The payload must be at most max_payload_size bytes (asserted: a message
/// builder bug, never input).
std::string encode_frame(std::uint16_t message_id, std::string_view payload, std::uint8_t src_device_id = 0,
                         std::uint8_t dst_device_id = 0);
inline std::string encode_frame(const Frame& f) {
  return encode_frame(f.message_id, f.payload, f.src_device_id, f.dst_device_id);
}

enum class FrameError { bad_start, too_long, bad_checksum };
std::string_view frame_error_name(FrameError e);

/// Incremental decoder for a byte stream (TCP). Feed whatever arrived; take frames out until
/// next() returns nothing. Bytes that cannot start a frame are skipped and counted.
class FrameDecoder {
 public:
  /// max_payload bounds what a peer may make us buffer (a client's request is tiny; an echogram
  /// reader allows the largest frame).
  explicit FrameDecoder(std::size_t max_payload = max_payload_size) : max_payload_(max_payload) {}
  void feed(std::string_view bytes) { buffer_.append(bytes.data(), bytes.size()); }
  /// The next complete frame, or nullopt when more bytes are needed. A bad frame is skipped (one
  /// byte at a time, so a good frame hidden behind garbage is still found) and its error counted.
  std::optional<Frame> next();
  std::uint64_t errors(FrameError e) const { return errors_[static_cast<std::size_t>(e)]; }
  std::uint64_t skipped_bytes() const { return skipped_; }
  std::size_t buffered() const { return buffer_.size(); }

 private:
  void skip(std::size_t n, FrameError why);
  std::string buffer_;
  std::size_t max_payload_;
  std::uint64_t errors_[3]{};
  std::uint64_t skipped_ = 0;
};

/// Little-endian writer and bounds-checked reader for payloads.
class Writer {
 public:
  Writer& u8(std::uint8_t v);
  Writer& u16(std::uint16_t v);
  Writer& u32(std::uint32_t v);
  Writer& u64(std::uint64_t v);
  Writer& f32(float v);
  Writer& f64(double v);
  Writer& bytes(std::string_view b);
  std::string take() { return std::move(out_); }
  const std::string& str() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  std::optional<std::uint8_t> u8();
  std::optional<std::uint16_t> u16();
  std::optional<std::uint32_t> u32();
  std::optional<std::uint64_t> u64();
  std::optional<float> f32();
  std::optional<double> f64();
  std::optional<std::string_view> bytes(std::size_t n);
  std::string_view rest() const { return in_.substr(pos_); }
  bool done() const { return pos_ == in_.size(); }

 private:
  std::string_view in_;
  std::size_t pos_ = 0;
};

}  // namespace echotwin::protocol::ping
