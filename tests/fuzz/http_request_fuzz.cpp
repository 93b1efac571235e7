// libFuzzer target over the daemon's HTTP request path (issue 18 item 9): Beast's request parser
// with the server's limits (server/http_server.cpp: 8 KiB of header, 64 KiB of body), fed in
// pieces as TCP delivers them, then the parsed request through HttpApi::handle_request
// (server/http_api.hpp), the very call the server's sessions make: the route table, the Host,
// Origin and Content-Type checks, the token and its back-off, the JSON bodies of /api/settings,
// /api/playback, /api/faults and the rest, the handlers, on a real Hub of the embedded default scene.
//
// The first byte picks how the request arrives (the piece size) and whom it meets: a server bound
// to 127.0.0.1 (control open to the console's own origin) or one that needs the token, and the
// client's address (the back-off's key). Invariants: nothing crashes, leaks or is undefined (ASan,
// UBSan); handle_request never throws and never answers 500 (a handler that threw); every answer
// has a status of 1xx-5xx; a refused write
// (any 4xx or 5xx answer to PUT /api/settings) leaves the settings as they were (all or nothing).
//
// Built in the project's own tree with clang (scripts/fuzz: build/fuzz-http, ECHOTWIN_FUZZ=ON).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/io_context.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <spdlog/spdlog.h>

#include "core/scene/scene.hpp"
#include "server/http_api.hpp"
#include "server/http_console.hpp"
#include "server/hub.hpp"

namespace http = boost::beast::http;
using namespace echotwin;
using namespace echotwin::server;

namespace {
void must(bool ok) {
  if (!ok) std::abort();
}
// The server's limits (server/http_server.cpp).
constexpr std::size_t max_header_bytes = 8 * 1024;
constexpr std::size_t max_body_bytes = 64 * 1024;

/// One server: a Hub of the embedded default scene and its HTTP API.
struct Server {
  boost::asio::io_context io;
  Hub hub;
  HttpApi api;
  Server(ControlPolicy policy)
      : hub(core::embedded_default_scene()),
        api(io, hub, std::move(policy), HttpOptions{OriginPolicy{{"bridge-pc.local"}, {"https://ecdis.example:8443"}}, {}}) {}
};

Server& server_for(bool token) {
  // Built once: a Hub is a whole ship (chart, engine); the state one input leaves (settings,
  // back-off) is what the next meets, as on a real connection.
  static Server open_server(ControlPolicy{true, ""});
  static Server token_server(ControlPolicy{false, "fuzz-control-token"});
  return token ? token_server : open_server;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // a refused request logs; millions of them fill nothing
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + (data[0] & 0x3f) * 4;
  const bool token = (data[0] & 0x40) != 0;
  const std::string peer = (data[0] & 0x80) ? "10.0.0.7" : "127.0.0.1";
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  http::request_parser<http::string_body> parser;
  parser.header_limit(max_header_bytes);
  parser.body_limit(max_body_bytes);
  parser.eager(true);
  boost::beast::error_code ec;
  std::string pending;
  for (std::size_t at = 0; at < bytes.size() && !ec && !parser.is_done(); at += piece) {
    pending.append(bytes.substr(at, piece));
    while (!pending.empty() && !parser.is_done()) {
      const std::size_t used = parser.put(boost::asio::buffer(pending), ec);
      if (ec == http::error::need_more) {
        ec = {};
        break;
      }
      if (ec) break;
      pending.erase(0, used);
      if (used == 0) break;
    }
  }
  if (!ec && !parser.is_done()) parser.put_eof(ec);
  if (ec || !parser.is_done()) return 0;
  const HttpRequest& req = parser.get();
  must(req.body().size() <= max_body_bytes);

  Server& s = server_for(token);
  const bool settings_write = req.method() == http::verb::put && req.target().starts_with("/api/settings");
  const std::string before = settings_write ? settings_json(s.hub).dump() : std::string();
  HttpResponse res;
  try {
    res = s.api.handle_request(req, peer);
  } catch (...) {
    std::abort();  // "Never throws on any request" (http_api.hpp)
  }
  const unsigned status = res.result_int();
  must(status >= 100 && status <= 599);
  // 500 is what the server answers when a handler threw (http_server.cpp): always a bug.
  must(status != 500);
  if (settings_write && status >= 400) must(settings_json(s.hub).dump() == before);
  // What a connection would then write: the answer serialises.
  (void)res.body().size();
  return 0;
}
