#pragma once
// A plain POSIX UDP sender for the CLI tools (the CLI does not use Asio).

#include <string>
#include <string_view>

namespace echotwin::cli {

class UdpSender {
 public:
  /// Resolves host:port (IPv4 or IPv6); throws std::runtime_error with the reason.
  UdpSender(const std::string& host, unsigned port);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;
  /// Sends one datagram; returns false (and leaves errno) on failure.
  bool send(std::string_view bytes);

 private:
  int fd_ = -1;
};

}  // namespace echotwin::cli
