#include "protocol/ping/frame.hpp"

#include <bit>
#include <cassert>
#include <cstring>

namespace echotwin::protocol::ping {

std::uint16_t checksum(std::string_view bytes) {
  std::uint32_t sum = 0;
  for (unsigned char c : bytes) sum += c;
  return static_cast<std::uint16_t>(sum & 0xffffu);
}

std::string encode_frame(std::uint16_t message_id, std::string_view payload, std::uint8_t src_device_id,
                         std::uint8_t dst_device_id) {
  assert(payload.size() <= max_payload_size);
  Writer w;
  w.u8('B').u8('R').u16(static_cast<std::uint16_t>(payload.size())).u16(message_id).u8(src_device_id).u8(dst_device_id);
  w.bytes(payload);
  const auto sum = checksum(w.str());
  w.u16(sum);
  return w.take();
}

std::string_view frame_error_name(FrameError e) {
  switch (e) {
    case FrameError::bad_start: return "bad_start";
    case FrameError::too_long: return "too_long";
    case FrameError::bad_checksum: return "bad_checksum";
  }
  return "unknown";
}

void FrameDecoder::skip(std::size_t n, FrameError why) {
  ++errors_[static_cast<std::size_t>(why)];
  skipped_ += n;
  buffer_.erase(0, n);
}

std::optional<Frame> FrameDecoder::next() {
  for (;;) {
    // Find the start; everything before it is garbage (counted once per run of garbage).
    const auto at = buffer_.find("BR");
    if (at == std::string::npos) {
      // Keep a trailing 'B': it may be the first half of a start split across reads.
      const std::size_t keep = !buffer_.empty() && buffer_.back() == 'B' ? 1 : 0;
      if (buffer_.size() > keep) skip(buffer_.size() - keep, FrameError::bad_start);
      return std::nullopt;
    }
    if (at > 0) {
      skip(at, FrameError::bad_start);
      continue;
    }
    if (buffer_.size() < header_size) return std::nullopt;
    Reader r(std::string_view(buffer_).substr(2, 6));
    const std::size_t length = *r.u16();
    const std::uint16_t id = *r.u16();
    const std::uint8_t src = *r.u8();
    const std::uint8_t dst = *r.u8();
    if (length > max_payload_) {
      skip(1, FrameError::too_long);
      continue;
    }
    const std::size_t total = header_size + length + checksum_size;
    if (buffer_.size() < total) return std::nullopt;
    const std::string_view whole(buffer_.data(), total);
    Reader cr(whole.substr(header_size + length));
    if (checksum(whole.substr(0, header_size + length)) != *cr.u16()) {
      skip(1, FrameError::bad_checksum);
      continue;
    }
    Frame f{id, src, dst, std::string(whole.substr(header_size, length))};
    buffer_.erase(0, total);
    return f;
  }
}

Writer& Writer::u8(std::uint8_t v) {
  out_.push_back(static_cast<char>(v));
  return *this;
}
Writer& Writer::u16(std::uint16_t v) { return u8(static_cast<std::uint8_t>(v)).u8(static_cast<std::uint8_t>(v >> 8)); }
Writer& Writer::u32(std::uint32_t v) {
  return u16(static_cast<std::uint16_t>(v)).u16(static_cast<std::uint16_t>(v >> 16));
}
Writer& Writer::u64(std::uint64_t v) {
  return u32(static_cast<std::uint32_t>(v)).u32(static_cast<std::uint32_t>(v >> 32));
}
Writer& Writer::f32(float v) { return u32(std::bit_cast<std::uint32_t>(v)); }
Writer& Writer::f64(double v) { return u64(std::bit_cast<std::uint64_t>(v)); }
Writer& Writer::bytes(std::string_view b) {
  out_.append(b.data(), b.size());
  return *this;
}

std::optional<std::string_view> Reader::bytes(std::size_t n) {
  if (in_.size() - pos_ < n) return std::nullopt;
  auto v = in_.substr(pos_, n);
  pos_ += n;
  return v;
}
std::optional<std::uint8_t> Reader::u8() {
  auto b = bytes(1);
  if (!b) return std::nullopt;
  return static_cast<std::uint8_t>((*b)[0]);
}
std::optional<std::uint16_t> Reader::u16() {
  auto b = bytes(2);
  if (!b) return std::nullopt;
  return static_cast<std::uint16_t>(static_cast<unsigned char>((*b)[0]) | (static_cast<unsigned char>((*b)[1]) << 8));
}
std::optional<std::uint32_t> Reader::u32() {
  auto lo = u16();
  if (!lo) return std::nullopt;
  auto hi = u16();
  if (!hi) return std::nullopt;
  return static_cast<std::uint32_t>(*lo) | (static_cast<std::uint32_t>(*hi) << 16);
}
std::optional<std::uint64_t> Reader::u64() {
  auto lo = u32();
  if (!lo) return std::nullopt;
  auto hi = u32();
  if (!hi) return std::nullopt;
  return static_cast<std::uint64_t>(*lo) | (static_cast<std::uint64_t>(*hi) << 32);
}
std::optional<float> Reader::f32() {
  auto v = u32();
  if (!v) return std::nullopt;
  return std::bit_cast<float>(*v);
}
std::optional<double> Reader::f64() {
  auto v = u64();
  if (!v) return std::nullopt;
  return std::bit_cast<double>(*v);
}

}  // namespace echotwin::protocol::ping
