#include "server/nmea_out.hpp"

#include "protocol/nmea/datagram.hpp"

namespace echotwin::server {

NmeaUdpOutput::NmeaUdpOutput(asio::io_context& io, const Endpoint& to, Hub& hub)
    : socket_(io), to_(resolve_address(to.address), to.port), hub_(hub) {
  socket_.open(to_.protocol());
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

}  // namespace echotwin::server
