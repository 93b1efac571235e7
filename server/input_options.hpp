#pragma once
// Options of the UDP NMEA inputs (kept apart from net.hpp so daemon.hpp needs no Asio).

#include <string>
#include <vector>

namespace echotwin::server {

struct UdpInputOptions {
  /// Local interface address on which to join multicast groups (IEC 61162-450 uses
  /// 239.192.0.x:6000x); empty = let the kernel choose.
  std::string multicast_interface;
  /// Sender addresses accepted; empty = any. Datagrams from others are counted as
  /// source_not_allowed and dropped unread.
  std::vector<std::string> allow;
};

}  // namespace echotwin::server
