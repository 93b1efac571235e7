#include "server/nmea_out.hpp"

#include <charconv>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "protocol/nmea/datagram.hpp"

namespace echotwin::server {

NmeaUdpOutput::NmeaUdpOutput(asio::io_context& io, const Endpoint& to, Hub& hub)
    : socket_(io), to_(resolve_address(to.address), to.port), hub_(hub) {
  socket_.open(to_.protocol());
  // A bridge LAN's usual set-up is a broadcast (255.255.255.255 or the subnet's, e.g.
  // 192.168.1.255; OpenCPN listens on udp://0.0.0.0:10110). Linux refuses a send to a broadcast
  // address without SO_BROADCAST (EACCES); on a unicast destination the option changes nothing.
  if (to_.address().is_v4() && !to_.address().is_multicast()) socket_.set_option(asio::socket_base::broadcast(true));
}

NmeaUdpOutput::NmeaUdpOutput(asio::io_context& io, const Iec450OutputConfig& cfg, Hub& hub)
    : socket_(io), to_(resolve_address(cfg.group), cfg.port), hub_(hub), iec450_(true), source_id_(cfg.source_id) {
  socket_.open(to_.protocol());
  if (to_.address().is_multicast()) {
    socket_.set_option(asio::ip::multicast::hops(cfg.ttl));
    socket_.set_option(asio::ip::multicast::enable_loopback(true));
    if (!cfg.interface.empty() && to_.address().is_v4())
      socket_.set_option(asio::ip::multicast::outbound_interface(resolve_address(cfg.interface).to_v4()));
  }
}

std::string NmeaUdpOutput::describe() const {
  return std::string(iec450_ ? "iec450://" : "udp://") + to_.address().to_string() + ":" + std::to_string(to_.port()) +
         (iec450_ ? " s:" + source_id_ : "");
}

void NmeaUdpOutput::send_one(std::shared_ptr<const std::string> d) {
  // Fire and forget: UDP never waits for a receiver; a full socket buffer is an error, counted.
  socket_.async_send_to(asio::buffer(*d), to_, [this, d](boost::system::error_code ec, std::size_t n) {
    if (ec == asio::error::operation_aborted) return;
    if (ec) {
      ++hub_.out.nmea_udp_errors;
      return;
    }
    ++hub_.out.nmea_udp_datagrams;
    hub_.out.nmea_udp_bytes += n;
  });
}

void NmeaUdpOutput::send(const NmeaBatch& batch, double unix_time_s) {
  if (batch.sentences.empty()) return;
  if (!iec450_) {
    send_one(std::make_shared<const std::string>(batch.joined()));
    return;
  }
  for (const auto& s : batch.sentences) {
    line_count_ = line_count_ % 999 + 1;  // n: 1..999 (IEC 61162-450 line count)
    send_one(std::make_shared<const std::string>(protocol::format_iec450(source_id_, line_count_, unix_time_s, s)));
  }
}

std::string SerialOutputConfig::to_string() const {
  return "serial://" + device + "?baud=" + std::to_string(baud) + "&framing=" + std::to_string(data_bits) + parity +
         std::to_string(stop_bits);
}

std::optional<SerialOutputConfig> parse_serial_output(std::string_view text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<SerialOutputConfig> {
    if (error) *error = "'" + std::string(text) + "': " + why;
    return std::nullopt;
  };
  constexpr std::string_view scheme = "serial://";
  if (text.substr(0, scheme.size()) != scheme) return fail("not serial://DEVICE");
  std::string_view rest = text.substr(scheme.size());
  SerialOutputConfig c;
  const auto q = rest.find('?');
  c.device = std::string(rest.substr(0, q));
  if (c.device.empty() || c.device[0] != '/') return fail("the device must be an absolute path, e.g. serial:///dev/ttyUSB0");
  std::string_view params = q == std::string_view::npos ? std::string_view{} : rest.substr(q + 1);
  while (!params.empty()) {
    const auto amp = params.find('&');
    const std::string_view kv = params.substr(0, amp);
    params = amp == std::string_view::npos ? std::string_view{} : params.substr(amp + 1);
    const auto eq = kv.find('=');
    const std::string_view k = kv.substr(0, eq), v = eq == std::string_view::npos ? std::string_view{} : kv.substr(eq + 1);
    if (k == "baud") {
      unsigned b = 0;
      const auto r = std::from_chars(v.data(), v.data() + v.size(), b);
      // The rates a termios line takes (POSIX plus Linux's higher ones) that NMEA devices use.
      static constexpr unsigned rates[] = {1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400};
      bool known = false;
      for (unsigned x : rates) known = known || x == b;
      if (r.ec != std::errc{} || r.ptr != v.data() + v.size() || !known)
        return fail("baud must be one of 1200 2400 4800 9600 19200 38400 57600 115200 230400");
      c.baud = b;
    } else if (k == "framing") {
      if (v.size() != 3 || v[0] < '5' || v[0] > '8' || (v[1] != 'N' && v[1] != 'E' && v[1] != 'O') || (v[2] != '1' && v[2] != '2'))
        return fail("framing must be data bits 5-8, parity N/E/O, stop bits 1/2, e.g. 8N1");
      c.data_bits = static_cast<unsigned>(v[0] - '0');
      c.parity = v[1];
      c.stop_bits = static_cast<unsigned>(v[2] - '0');
    } else {
      return fail("unknown parameter '" + std::string(k) + "' (baud, framing)");
    }
  }
  return c;
}

NmeaSerialOutput::NmeaSerialOutput(asio::io_context& io, const SerialOutputConfig& cfg) : port_(io), cfg_(cfg) {
  using sp = asio::serial_port_base;
  boost::system::error_code ec;
  port_.open(cfg.device, ec);
  if (!ec) port_.set_option(sp::baud_rate(cfg.baud), ec);
  if (!ec) port_.set_option(sp::character_size(cfg.data_bits), ec);
  if (!ec)
    port_.set_option(sp::parity(cfg.parity == 'E'   ? sp::parity::even
                                : cfg.parity == 'O' ? sp::parity::odd
                                                    : sp::parity::none),
                     ec);
  if (!ec) port_.set_option(sp::stop_bits(cfg.stop_bits == 2 ? sp::stop_bits::two : sp::stop_bits::one), ec);
  if (!ec) port_.set_option(sp::flow_control(sp::flow_control::none), ec);
  if (ec) throw std::runtime_error("nmea serial output " + cfg.device + ": " + ec.message());
}

void NmeaSerialOutput::send(const NmeaBatch& batch) {
  if (batch.sentences.empty()) return;
  pending_.push_back(batch.joined());
  while (pending_.size() > max_pending) {
    pending_.pop_front();
    ++dropped_;
  }
  if (!writing_) write_next();
}

void NmeaSerialOutput::write_next() {
  if (pending_.empty()) {
    writing_ = false;
    return;
  }
  writing_ = true;
  auto buf = std::make_shared<std::string>(std::move(pending_.front()));
  pending_.pop_front();
  asio::async_write(port_, asio::buffer(*buf), [this, buf](boost::system::error_code ec, std::size_t n) {
    if (ec == asio::error::operation_aborted) return;
    bytes_ += n;
    if (ec && errors_++ == 0) spdlog::warn("nmea serial output {}: {}", cfg_.device, ec.message());
    write_next();
  });
}

}  // namespace echotwin::server
