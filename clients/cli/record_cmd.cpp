// echotwin record --listen udp://ADDR:PORT [--listen ...] --out FILE: every input datagram as
// received, with its receive time, sender and the address it came in on, in the record file format
// (protocol/nmea/record_file.hpp, docs/protocol.md "Record files"). Stops cleanly on SIGINT,
// SIGTERM, after --duration-s or after --count datagrams.

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "clients/cli/command.hpp"
#include "protocol/nmea/record_file.hpp"

namespace echotwin::cli {

namespace {

volatile std::sig_atomic_t stop_signal = 0;

struct RecordArgs {
  std::vector<std::string> listen;
  std::string out;
  double duration_s = 0.0;   ///< 0 = until a signal
  std::uint64_t count = 0;   ///< 0 = no limit
  std::string interface;     ///< local IPv4 address on which to join multicast inputs; empty = the kernel's choice
};

struct HostPort {
  std::string host;
  std::string port;
};

/// "udp://ADDR:PORT" or "udp://[IPv6]:PORT"; nullopt when it is not that.
std::optional<HostPort> parse_udp(const std::string& text) {
  if (text.rfind("udp://", 0) != 0) return std::nullopt;
  std::string rest = text.substr(6);
  HostPort hp;
  if (!rest.empty() && rest.front() == '[') {
    const auto close = rest.find("]:");
    if (close == std::string::npos) return std::nullopt;
    hp.host = rest.substr(1, close - 1);
    hp.port = rest.substr(close + 2);
  } else {
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos || colon == 0) return std::nullopt;
    hp.host = rest.substr(0, colon);
    hp.port = rest.substr(colon + 1);
  }
  if (hp.port.empty() || hp.port.size() > 5 || hp.port.find_first_not_of("0123456789") != std::string::npos ||
      std::stoul(hp.port) > 65535)
    return std::nullopt;
  return hp;
}

std::string udp_url(const sockaddr_storage& a) {
  char host[INET6_ADDRSTRLEN] = "?";
  unsigned port = 0;
  if (a.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
    inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host);
    port = ntohs(v4->sin_port);
    return "udp://" + std::string(host) + ":" + std::to_string(port);
  }
  const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
  inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host);
  port = ntohs(v6->sin6_port);
  return "udp://[" + std::string(host) + "]:" + std::to_string(port);
}

struct Listener {
  int fd = -1;
  std::string url;  ///< what it is bound to (the actual port when 0 was asked)
};

/// Binds one input; a multicast address is joined (as echotwind's --nmea-in does), sharing the
/// port with a daemon on the same host. Returns an error text, or empty.
std::string open_listener(const HostPort& hp, const std::string& interface, Listener& l) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICHOST | AI_PASSIVE;
  addrinfo* res = nullptr;
  if (int rc = getaddrinfo(hp.host.c_str(), hp.port.c_str(), &hints, &res); rc != 0)
    return "'" + hp.host + "' is not an IP address: " + gai_strerror(rc);
  std::unique_ptr<addrinfo, decltype(&freeaddrinfo)> guard(res, freeaddrinfo);
  l.fd = ::socket(res->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (l.fd < 0) return std::strerror(errno);
  bool multicast = false;
  if (res->ai_family == AF_INET)
    multicast = IN_MULTICAST(ntohl(reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr.s_addr));
  else
    multicast = IN6_IS_ADDR_MULTICAST(&reinterpret_cast<const sockaddr_in6*>(res->ai_addr)->sin6_addr);
  if (multicast) {
    const int one = 1;
    setsockopt(l.fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  }
  const int buf = 4 << 20;  // bursts after a link gap must not overflow the kernel queue
  setsockopt(l.fd, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
  if (::bind(l.fd, res->ai_addr, res->ai_addrlen) != 0) return std::strerror(errno);
  if (multicast) {
    int rc = 0;
    if (res->ai_family == AF_INET) {
      ip_mreq m{};
      m.imr_multiaddr = reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr;
      m.imr_interface.s_addr = htonl(INADDR_ANY);
      if (!interface.empty() && inet_pton(AF_INET, interface.c_str(), &m.imr_interface) != 1)
        return "--interface '" + interface + "' is not an IPv4 address";
      rc = setsockopt(l.fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m);
    } else {
      ipv6_mreq m{};
      m.ipv6mr_multiaddr = reinterpret_cast<const sockaddr_in6*>(res->ai_addr)->sin6_addr;
      rc = setsockopt(l.fd, IPPROTO_IPV6, IPV6_JOIN_GROUP, &m, sizeof m);
    }
    if (rc != 0) return std::string("cannot join the group: ") + std::strerror(errno);
  }
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  getsockname(l.fd, reinterpret_cast<sockaddr*>(&bound), &len);
  l.url = udp_url(bound);
  return {};
}

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

int run_record(const RecordArgs& a) {
  std::vector<Listener> listeners;
  const auto close_all = [&] {
    for (auto& l : listeners)
      if (l.fd >= 0) ::close(l.fd);
  };
  for (const auto& text : a.listen) {
    Listener l;
    const auto err = open_listener(*parse_udp(text), a.interface, l);
    listeners.push_back(l);
    if (!err.empty()) {
      std::cerr << "echotwin record: cannot listen on " << text << ": " << err << "\n";
      close_all();
      return 1;
    }
  }
  // The file is created only once every input is open, so a bad --listen leaves it untouched.
  std::FILE* out = a.out == "-" ? stdout : std::fopen(a.out.c_str(), "wb");
  if (!out) {
    std::cerr << "echotwin record: cannot write '" << a.out << "': " << std::strerror(errno) << "\n";
    close_all();
    return 1;
  }
  std::string words = "listen=";
  for (std::size_t i = 0; i < listeners.size(); ++i) words += (i ? "," : "") + listeners[i].url;
  const auto head = protocol::format_record_header(words);
  std::fwrite(head.data(), 1, head.size(), out);
  std::fflush(out);
  for (const auto& l : listeners) std::cerr << "echotwin record: listening on " << l.url << "\n";
  std::cerr.flush();

  struct sigaction sa{};
  sa.sa_handler = [](int) { stop_signal = 1; };
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::vector<pollfd> fds;
  for (const auto& l : listeners) fds.push_back({l.fd, POLLIN, 0});
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t n = 0;
  std::set<std::string> sources;
  std::vector<char> buf(65536);
  bool failed = false;
  while (!stop_signal && !failed && (a.count == 0 || n < a.count)) {
    int wait_ms = 200;
    if (a.duration_s > 0) {
      const double left = a.duration_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (left <= 0) break;
      wait_ms = std::min(wait_ms, static_cast<int>(left * 1000.0) + 1);
    }
    const int rc = ::poll(fds.data(), fds.size(), wait_ms);
    if (rc < 0) {
      if (errno == EINTR) continue;
      std::cerr << "echotwin record: poll: " << std::strerror(errno) << "\n";
      failed = true;
      break;
    }
    for (std::size_t i = 0; i < fds.size() && !failed; ++i) {
      if (!(fds[i].revents & POLLIN)) continue;
      // Everything queued on this socket now, each datagram stamped as it is taken.
      while (a.count == 0 || n < a.count) {
        sockaddr_storage from{};
        socklen_t flen = sizeof from;
        const auto got = ::recvfrom(fds[i].fd, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &flen);
        if (got < 0) break;  // EAGAIN: drained
        protocol::RecordedDatagram d;
        d.receive_t_s = unix_now_s();
        d.source = udp_url(from);
        d.destination = listeners[i].url;
        d.bytes.assign(buf.data(), static_cast<std::size_t>(got));
        const auto text = protocol::format_record(d);
        if (std::fwrite(text.data(), 1, text.size(), out) != text.size()) {
          std::cerr << "echotwin record: writing '" << a.out << "': " << std::strerror(errno) << "\n";
          failed = true;
          break;
        }
        sources.insert(d.source);
        ++n;
      }
    }
    // Flushed after every wake-up: a kill loses at most what arrived in the last poll round.
    if (std::fflush(out) != 0 && !failed) {
      std::cerr << "echotwin record: writing '" << a.out << "': " << std::strerror(errno) << "\n";
      failed = true;
    }
  }
  close_all();
  if (out != stdout && std::fclose(out) != 0 && !failed) {
    std::cerr << "echotwin record: closing '" << a.out << "': " << std::strerror(errno) << "\n";
    failed = true;
  }
  std::cerr << "echotwin record: " << n << " datagrams from " << sources.size() << " sources to " << a.out << "\n";
  return failed ? 1 : 0;
}

const RegisterCommand reg([](CLI::App& root) {
  auto args = std::make_shared<RecordArgs>();
  auto* sub = root.add_subcommand("record", "Record every input datagram with receive time and source (record file, "
                                            "docs/protocol.md)");
  sub->add_option("--listen", args->listen, "Input to record, udp://ADDR:PORT (a multicast ADDR is joined; port 0 = "
                                            "any, printed on stderr) (repeatable)")
      ->required()
      ->check([](const std::string& v) {
        return parse_udp(v) ? std::string{} : "'" + v + "' is not udp://ADDR:PORT";
      });
  sub->add_option("--out", args->out, "Record file to write (replaced), '-' for stdout")->required();
  sub->add_option("--duration-s", args->duration_s, "Stop after this long (default: at SIGINT or SIGTERM)")
      ->check(CLI::Range(0.0, 1e9));
  sub->add_option("--count", args->count, "Stop after this many datagrams");
  sub->add_option("--interface", args->interface,
                  "Local IPv4 address on which to join multicast inputs (as echotwind --nmea-in-interface)");
  sub->callback([args] {
    const int rc = run_record(*args);
    if (rc != 0) throw ExitStatus{rc};
  });
});

}  // namespace

}  // namespace echotwin::cli
