// HTTP and WebSocket (Boost.Beast) on one port (DESIGN §5.2). The routes are one table
// (HttpApi::Core::table below, one row a route: method, path, ship, control, body type, handler):
//   /, /index.html, ... the browser console (clients/web/, embedded: server/web_assets.hpp)
//   /ws                  console WebSocket: ping frames, state, settings, control (ws_console.hpp)
//   /api/state           own-ship state, latest sounding, input counters (JSON)
//   /api/settings        GET the settings, PUT a partial settings object (JSON)
//   /api/playback        GET the playback status, POST pause/speed/seek (echotwind --play)
//   /api/faults          GET the instructor faults in force, POST one (server/faults.hpp)
//   /api/scene           the scene summary the console's scene page shows
//   /api/ships           the daemon's ships: id, index, scene name (the console's ship selector)
//   /api/backscatter     S_b against grazing angle for the seed sediments (?frequency_hz=)
//   /api/logbook         the depth record (?from=&to= in s UTC, format=json|csv)
//   /metrics             Prometheus text
// A row with `ship` takes ?ship=ID|INDEX (find_ship; ship 0 without it; 404 naming the ship when
// there is none): each ship has its own ConsoleFeed, so a console sees only its ship's pings,
// settings and state. A path no row names is 404 whatever the method; a method its row does not
// take is 405 with the row's Allow.
// One request at a time per connection, bounded header and body sizes, a read timeout, the daemon's
// connection limits (server/net.hpp ConnectionGate), and an error status (with a text reason) for
// anything else. Where a request comes from (issue 18 item 1, docs/operations.md "Where requests
// come from"): every request's Host must name us (an IP literal, localhost, http_allowed_hosts:
// no DNS rebinding); /ws, PUT, POST and OPTIONS from a browser page must come from the console's
// own origin or http_allowed_origins; JSON bodies must say application/json (415 otherwise, so no
// cross-site "simple" request is ever read); CORS preflights are answered for allowed origins only.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <vector>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include "server/http_api.hpp"
#include "server/http_console.hpp"
#include "server/logbook.hpp"
#include "server/net.hpp"
#include "server/web_assets.hpp"
#include "server/ws_console.hpp"

namespace echotwin::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;

std::string allow_header(unsigned methods) {
  std::string out;
  auto add = [&](const char* m) { out += (out.empty() ? "" : ", ") + std::string(m); };
  if (methods & http_get) {
    add("GET");
    add("HEAD");
  }
  if (methods & http_put) add("PUT");
  if (methods & http_post) add("POST");
  add("OPTIONS");
  return out;
}

RouteMatch match_route(const std::vector<HttpRoute>& table, http::verb method, std::string_view path) {
  unsigned bit = 0;
  switch (method) {
    case http::verb::get:
    case http::verb::head: bit = http_get; break;
    case http::verb::put: bit = http_put; break;
    case http::verb::post: bit = http_post; break;
    default: break;  // DELETE, PATCH, BREW, ...: no row takes them
  }
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto& r = table[i];
    if (r.prefix ? path.substr(0, r.path.size()) != r.path : path != r.path) continue;
    if (!(r.methods & bit)) return {RouteMatch::Kind::method_not_allowed, i, allow_header(r.methods)};
    return {RouteMatch::Kind::found, i, {}};
  }
  return {};
}

namespace {

constexpr std::size_t max_header_bytes = 8 * 1024;
constexpr std::size_t max_body_bytes = 64 * 1024;

/// What this server refused, for /metrics (beside the hub's and the gate's counters).
struct HttpCounters {
  std::uint64_t host_refused = 0;          ///< Host not ours (DNS rebinding, a wrong name)
  std::uint64_t origin_refused = 0;        ///< a foreign page's /ws, PUT, POST or preflight
  std::uint64_t content_type_refused = 0;  ///< a JSON body that did not say application/json
  std::uint64_t preflights = 0;            ///< CORS preflights answered for an allowed origin
};

std::string bearer_token(const HttpRequest& req) {
  const auto field = req[http::field::authorization];
  const std::string_view auth(field.data(), field.size());
  constexpr std::string_view prefix = "Bearer ";
  if (auth.size() > prefix.size() && auth.substr(0, prefix.size()) == prefix) return std::string(auth.substr(prefix.size()));
  return {};
}

/// A message may quote the request (a ship id, a key): bytes that are not UTF-8 become U+FFFD, or
/// dump() throws and the request is answered by std::terminate (found by tests/fuzz/http_request_fuzz).
std::string json_error(const std::string& message) {
  return nlohmann::json{{"error", message}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

/// A header value for an error text: at most 100 printable ASCII characters.
std::string printable(std::string_view raw) {
  std::string out;
  for (char c : raw.substr(0, 100)) out.push_back(c >= 0x20 && c <= 0x7e ? c : '?');
  return out;
}

/// One ConsoleFeed per ship of the daemon, in fleet order (feeds[0] is ship 0's).
using ConsoleFeeds = std::vector<std::shared_ptr<ConsoleFeed>>;

/// /api/ships: {"ships": [{"id", "index", "scene"}]} in fleet order (a hub without a fleet: itself).
std::string ships_json(const Hub& hub) {
  nlohmann::json ships = nlohmann::json::array();
  auto add = [&](const Hub& h) { ships.push_back({{"id", h.ship_id}, {"index", h.ship_index}, {"scene", h.scene.name}}); };
  if (hub.fleet && !hub.fleet->empty())
    for (const Hub* h : *hub.fleet) add(*h);
  else
    add(hub);
  return nlohmann::json{{"ships", ships}}.dump() + "\n";
}

std::shared_ptr<HttpResponse> make_response(http::status st, const std::string& type, std::string body, unsigned version,
                                            bool keep_alive, const std::string& cors_origin = {},
                                            const char* cache = "no-store", const std::string& retry_after_s = {}) {
  auto res = std::make_shared<HttpResponse>(st, version);
  res->set(http::field::server, "echotwind");
  res->set(http::field::content_type, type);
  res->set(http::field::cache_control, cache);
  if (!retry_after_s.empty()) res->set(http::field::retry_after, retry_after_s);
  if (!cors_origin.empty()) {
    // An allow-listed origin may read what it asked for; nobody else gets CORS headers.
    res->set(http::field::access_control_allow_origin, cors_origin);
    res->set(http::field::vary, "Origin");
  }
  res->keep_alive(keep_alive);
  res->body() = std::move(body);
  res->prepare_payload();
  return res;
}

/// How a request is answered: a response now; the connection handed to a console feed (/ws); or
/// a response that work off the io thread computes (the logbook).
struct Answer {
  enum class Kind { respond, websocket, deferred } kind = Kind::respond;
  std::shared_ptr<HttpResponse> response;
  ConsoleFeed* feed = nullptr;  ///< websocket: the ship's feed, which takes the connection
  ConsoleAccess access;         ///< websocket: what the console may do
  std::function<std::shared_ptr<HttpResponse>()> work;  ///< deferred
};

/// One request being answered, and what the connection it came on knows.
struct Exchange {
  Exchange(const HttpRequest& r, const std::string& p, unsigned& w) : req(r), peer(p), wrong_tokens(w) {}
  const HttpRequest& req;
  const std::string& peer;   ///< the client's address (the token back-off's key)
  unsigned& wrong_tokens;    ///< on this connection
  std::string path;
  std::map<std::string, std::string> query;
  double now_s = 0.0;
  unsigned version = 11;
  bool keep_alive = false;
  RequestOrigin origin = RequestOrigin::none;
  std::string cors_origin;   ///< the request's Origin when allow-listed (echoed in CORS headers)
  ConsoleFeed* feed = nullptr;  ///< the route's ship (ship 0's for rows without `ship`)

  Answer reply(http::status st, const std::string& type, std::string body, const char* cache = "no-store") const {
    return reply_ka(st, type, std::move(body), keep_alive, cache);
  }
  Answer reply_ka(http::status st, const std::string& type, std::string body, bool ka, const char* cache = "no-store",
                  const std::string& retry_after_s = {}) const {
    Answer a;
    a.response = make_response(st, type, std::move(body), version, ka, cors_origin, cache, retry_after_s);
    return a;
  }
  Answer text(http::status st, std::string body) const { return reply(st, "text/plain", std::move(body)); }
  Answer json(http::status st, std::string body) const { return reply(st, "application/json", std::move(body)); }
};

const WebAsset* lookup_asset(std::string_view path) {
  if (path == "/") path = "/index.html";
  for (const auto& a : web_assets())
    if (a.path == path) return &a;
  return nullptr;
}

}  // namespace

/// The server's shared pieces every session reads, the route table and its handlers.
struct HttpApi::Core {
  using Handler = Answer (Core::*)(Exchange&);
  struct Row {
    HttpRoute route;
    Handler handler;
  };

  Core(asio::io_context& io, Hub& h, const ControlPolicy& policy, HttpOptions o)
      : hub(h), feeds(make_feeds(io, h, policy, o.fanout)), feed(feeds->front()), origins(std::move(o.origins)),
        // Browsers open about six connections per host; several consoles and tabs from one bridge
        // PC stay well inside the default per-address limit, a connection flood does not.
        gate(o.gate ? std::move(o.gate) : std::make_shared<ConnectionGate>(ConnectionGate::Options{})) {
    // The table, tried in order. A route is one row: {path, prefix, methods, ship, control, body,
    // own_origin_only}, handler.
    const Row rows[] = {
        {{"/ws", false, http_get, true, false, RouteBody::none, true}, &Core::ws},
        {{"/api/state", false, http_get, true}, &Core::state},
        {{"/api/settings", false, http_get | http_put, true, true, RouteBody::json}, &Core::settings},
        {{"/api/playback", false, http_get | http_post, false, true, RouteBody::json}, &Core::playback},
        // Instructor faults (server/faults.hpp) under the control rules of PUT /api/settings; the
        // body is read by faults_http, which refuses what is not a JSON object.
        {{"/api/faults", false, http_get | http_post, true, true, RouteBody::json}, &Core::faults},
        {{"/api/scene", false, http_get, true}, &Core::scene},
        {{"/api/ships", false, http_get}, &Core::ships},
        {{"/api/backscatter", false, http_get}, &Core::backscatter},
        {{"/api/logbook", false, http_get, true}, &Core::logbook},
        {{"/metrics", false, http_get, true}, &Core::metrics},
        {{"/", false, http_get}, &Core::asset},
    };
    for (const auto& r : rows) add(r);
    // The console's files, a row each (so a path that is not one is 404, not 405).
    for (const auto& a : web_assets())
      if (a.path != "/") add({{std::string(a.path), false, http_get}, &Core::asset});
  }

  void add(Row r) {
    routes.push_back(std::move(r.route));
    handlers.push_back(r.handler);
  }

  /// One feed per ship (fleet order), every one under the server's one control policy.
  static std::shared_ptr<const ConsoleFeeds> make_feeds(asio::io_context& io, Hub& hub, const ControlPolicy& policy,
                                                        FanoutPool* fanout) {
    auto f = std::make_shared<ConsoleFeeds>();
    if (hub.fleet && !hub.fleet->empty())
      for (Hub* h : *hub.fleet) f->push_back(std::make_shared<ConsoleFeed>(io, *h, policy, fanout));
    else
      f->push_back(std::make_shared<ConsoleFeed>(io, hub, policy, fanout));
    return f;
  }

  /// The whole of one request: the checks every request passes, then its row.
  /// Every request gets an answer: a handler that throws (a bug) answers 500 and the daemon goes
  /// on; a client's bytes never reach std::terminate. The fuzz target treats a 500 as a finding.
  Answer answer(const HttpRequest& req, const std::string& peer, unsigned& wrong_tokens) {
    const unsigned version = req.version();
    auto failed = [version](const char* what) {
      static std::atomic<unsigned> failures{0};
      if (failures++ % 1000 == 0) spdlog::error("http: a request handler failed ({} so far): {}", failures.load(), what);
      return make_response(http::status::internal_server_error, "application/json", json_error("internal error"), version,
                           false);
    };
    Answer a;
    try {
      a = answer_checked(req, peer, wrong_tokens);
    } catch (const std::exception& e) {
      a = Answer{};
      a.response = failed(e.what());
      return a;
    }
    if (a.kind == Answer::Kind::deferred)
      a.work = [work = std::move(a.work), failed]() {
        try {
          return work();
        } catch (const std::exception& e) {
          return failed(e.what());
        }
      };
    return a;
  }

  Answer answer_checked(const HttpRequest& req, const std::string& peer, unsigned& wrong_tokens) {
    ++hub.out.http_requests;
    Exchange ex(req, peer, wrong_tokens);
    ex.now_s = clock_now_s(hub);
    ex.version = req.version();
    ex.keep_alive = req.keep_alive();
    const std::string target(req.target());
    const auto qpos = target.find('?');
    ex.path = target.substr(0, qpos);
    const auto query = parse_query(qpos == std::string::npos ? std::string_view() : std::string_view(target).substr(qpos + 1));
    if (!query) return ex.reply_ka(http::status::bad_request, "text/plain", "bad request: malformed query string\n", false);
    ex.query = *query;
    // Where it comes from, before anything else is read (issue 18 item 1).
    const std::string host(req[http::field::host]);
    if (host.empty() ? ex.version >= 11 : !host_allowed(origins, host)) {
      ++counters.host_refused;
      return ex.reply_ka(http::status::forbidden, "text/plain",
                         "Host '" + printable(host) + "' is not a name of this server (an IP address, localhost, or "
                         "config http_allowed_hosts)\n", false);
    }
    const std::string origin_text(req[http::field::origin]);
    ex.origin = classify_origin(origins, origin_text, host);
    ex.cors_origin = ex.origin == RequestOrigin::allowed ? origin_text : std::string();
    if (req.method() == http::verb::options) return preflight(ex, origin_text);
    const bool reads_only = req.method() == http::verb::get || req.method() == http::verb::head;
    const auto m = match_route(routes, req.method(), ex.path);
    const HttpRoute* route = m.kind == RouteMatch::Kind::not_found ? nullptr : &routes[m.index];
    if (ex.origin == RequestOrigin::foreign && (!reads_only || (route && route->own_origin_only))) {
      ++counters.origin_refused;
      return ex.reply_ka(http::status::forbidden, "text/plain",
                         "Origin '" + printable(origin_text) + "' may not use this server (config http_allowed_origins)\n",
                         false);
    }
    if (m.kind == RouteMatch::Kind::not_found) return ex.text(http::status::not_found, "not found\n");
    if (m.kind == RouteMatch::Kind::method_not_allowed) {
      auto a = ex.text(http::status::method_not_allowed, "method not allowed\n");
      a.response->set(http::field::allow, m.allow);
      return a;
    }
    if (!reads_only && route->body == RouteBody::json && !is_json_content_type(std::string(req[http::field::content_type]))) {
      ++counters.content_type_refused;
      return ex.json(http::status::unsupported_media_type,
                     json_error("the body must be JSON and say so: Content-Type: application/json"));
    }
    ex.feed = feed.get();
    if (route->ship) {
      if (auto it = ex.query.find("ship"); it != ex.query.end()) {
        ex.feed = ship_feed(it->second);
        if (!ex.feed) return ex.json(http::status::not_found, json_error("ship: no ship '" + it->second + "'"));
      }
    }
    if (!reads_only && route->control)
      if (auto refused = may_control(ex)) return std::move(*refused);
    return (this->*handlers[m.index])(ex);
  }

  /// The console feed of the ship a "?ship=" value names (as find_ship), or nullptr.
  ConsoleFeed* ship_feed(const std::string& ship) const {
    if (const Hub* h = find_ship(hub, ship))
      for (const auto& f : *feeds)
        if (&f->hub() == h) return f.get();
    return nullptr;
  }

  /// The control rule for this request: the feed's, but a page of an allow-listed origin needs
  /// the token even where control is open (only the console's own pages and non-browser clients
  /// control a 127.0.0.1 server without it).
  static ControlPolicy request_policy(const Exchange& ex, const ConsoleFeed& f) {
    ControlPolicy p = f.policy();
    if (ex.origin == RequestOrigin::allowed) p.open = false;
    return p;
  }

  /// The control rules (DESIGN §6) for a request on a feed's ship, with the wrong-token back-off:
  /// nothing when they allow it; when they refuse, counts it and answers 403 (429 while the
  /// address is locked out).
  std::optional<Answer> may_control(Exchange& ex) {
    ConsoleFeed& f = *ex.feed;
    const ControlPolicy policy = request_policy(ex, f);
    if (policy.open) return std::nullopt;
    const std::string token = bearer_token(ex.req);
    auto& guard = gate->tokens;
    ++f.hub().out.control_refused;
    if (policy.token.empty())
      return ex.json(http::status::forbidden,
                     json_error("this server is view-only: it is not on 127.0.0.1 or ::1 and no control_token is configured"));
    if (token.empty())
      return ex.json(http::status::forbidden,
                     json_error("control needs the token (Authorization: Bearer ...) when the daemon is not on 127.0.0.1"));
    switch (guard.check(ex.peer, policy.token, token, wall_clock_s())) {
      case TokenGuard::Check::ok:
        --f.hub().out.control_refused;
        return std::nullopt;
      case TokenGuard::Check::locked: {
        const int wait_s = static_cast<int>(std::ceil(guard.locked_for_s(ex.peer, wall_clock_s())));
        return ex.reply_ka(http::status::too_many_requests, "application/json",
                           json_error("too many wrong tokens from this address: try again in " + std::to_string(wait_s) + " s"),
                           false, "no-store", std::to_string(wait_s));
      }
      case TokenGuard::Check::wrong:
        break;
    }
    // A wrong token ends the connection after max_wrong_tokens_per_connection of them.
    const bool keep = ex.keep_alive && ++ex.wrong_tokens < max_wrong_tokens_per_connection;
    return ex.reply_ka(http::status::forbidden, "application/json", json_error("wrong token"), keep);
  }

  /// OPTIONS: a CORS preflight. Answered with the CORS headers for an allow-listed origin only;
  /// a foreign page's is refused, so its browser never sends the request it wanted to.
  Answer preflight(Exchange& ex, const std::string& origin) {
    if (ex.origin != RequestOrigin::allowed) {
      const bool foreign = ex.origin == RequestOrigin::foreign;
      if (foreign) ++counters.origin_refused;
      return ex.text(foreign ? http::status::forbidden : http::status::no_content,
                     foreign ? "Origin '" + printable(origin) + "' may not use this server (config http_allowed_origins)\n"
                             : std::string());
    }
    ++counters.preflights;
    Answer a;
    a.response = std::make_shared<HttpResponse>(http::status::no_content, ex.version);
    auto& res = *a.response;
    res.set(http::field::server, "echotwind");
    res.set(http::field::access_control_allow_origin, origin);
    res.set(http::field::access_control_allow_methods, "GET, HEAD, PUT, POST");
    res.set(http::field::access_control_allow_headers, "Content-Type, Authorization");
    res.set(http::field::access_control_max_age, "600");
    res.set(http::field::vary, "Origin");
    res.keep_alive(ex.keep_alive);
    res.prepare_payload();
    return a;
  }

  // --- The handlers: one per row; the row's checks have passed. ---

  Answer ws(Exchange& ex) {
    if (!websocket::is_upgrade(ex.req)) return ex.text(http::status::upgrade_required, "/ws is a WebSocket endpoint\n");
    std::string token = bearer_token(ex.req);
    if (auto it = ex.query.find("token"); it != ex.query.end()) token = it->second;
    Answer a;
    a.kind = Answer::Kind::websocket;
    a.feed = ex.feed;
    a.access.policy = request_policy(ex, *ex.feed);
    a.access.tokens = std::shared_ptr<TokenGuard>(gate, &gate->tokens);
    a.access.address = ex.peer;
    a.access.control = a.access.policy.open;
    if (!a.access.control && !token.empty() && !a.access.policy.token.empty())
      a.access.control = a.access.tokens->check(ex.peer, a.access.policy.token, token, wall_clock_s()) == TokenGuard::Check::ok;
    return a;
  }

  Answer state(Exchange& ex) {
    // The control access of this server (issue 18): "open", "token" or "none" (view-only).
    auto j = nlohmann::json::parse(render_state_json(ex.feed->hub(), ex.now_s), nullptr, false);
    if (j.is_object()) j["control_access"] = access_name(request_policy(ex, *feed));
    return ex.json(http::status::ok, j.dump() + "\n");
  }

  Answer metrics(Exchange& ex) {
    // Without ?ship=: every ship in one scrape, each series labelled ship="ID" (docs/operations.md);
    // the console counters belong to this HTTP server and come with every ship's /metrics.
    const bool one_ship = ex.query.count("ship") > 0;
    return ex.reply(http::status::ok, "text/plain; version=0.0.4",
                    (one_ship ? render_metrics(ex.feed->hub(), ex.now_s) : render_fleet_metrics(hub, ex.now_s)) +
                        console_metrics() + render_process_metrics());
  }

  Answer settings(Exchange& ex) {
    if (ex.req.method() != http::verb::put) return ex.json(http::status::ok, ex.feed->settings().dump() + "\n");
    auto patch = nlohmann::json::parse(ex.req.body(), nullptr, /*allow_exceptions=*/false);
    if (patch.is_discarded() || !patch.is_object())
      return ex.json(http::status::bad_request, json_error("the body must be a JSON object of settings"));
    const auto outcome = ex.feed->apply(std::move(patch));
    if (!outcome.ok) return ex.json(http::status::bad_request, json_error(outcome.error));
    return ex.json(http::status::ok, ex.feed->settings().dump() + "\n");
  }

  /// /api/playback (echotwind --play): GET the status; POST {"paused", "speed", "seek_s",
  /// "seek_by_s"} under the control rules of /api/settings. 404 when the daemon runs live.
  Answer playback(Exchange& ex) {
    PlaybackControl* pb = hub.playback;
    if (!pb)
      return ex.json(http::status::not_found, json_error("the daemon runs live: no recording is playing (echotwind --play FILE)"));
    if (ex.req.method() != http::verb::post) return ex.json(http::status::ok, pb->status().dump() + "\n");
    const auto request = nlohmann::json::parse(ex.req.body(), nullptr, /*allow_exceptions=*/false);
    if (request.is_discarded()) {
      ++hub.out.control_refused;
      return ex.json(http::status::bad_request,
                     json_error("the body must be a JSON object (not JSON, or a number beyond a double's range)"));
    }
    // Through the console feed, so that every console shows the change at once.
    const auto outcome = feed->playback(request);
    if (!outcome.ok) return ex.json(http::status::bad_request, json_error(outcome.error));
    return ex.json(http::status::ok, pb->status().dump() + "\n");
  }

  Answer faults(Exchange& ex) {
    const auto a = faults_http(ex.feed->hub(), ex.req.method() != http::verb::post, ex.req.body());
    return ex.json(static_cast<http::status>(a.status), a.body);
  }

  Answer scene(Exchange& ex) {
    const Hub& h = ex.feed->hub();
    return ex.json(http::status::ok, scene_summary_json(h.scene, h.scene_label).dump() + "\n");
  }

  Answer ships(Exchange& ex) { return ex.json(http::status::ok, ships_json(hub)); }

  Answer backscatter(Exchange& ex) {
    double f = hub.scene.transducer.frequencies_hz.empty() ? 50000.0 : hub.scene.transducer.frequencies_hz.front();
    if (auto it = ex.query.find("frequency_hz"); it != ex.query.end()) {
      char* end = nullptr;
      f = std::strtod(it->second.c_str(), &end);
      if (it->second.empty() || end != it->second.c_str() + it->second.size()) f = std::nan("");
    }
    auto j = backscatter_curves_json(f);
    if (!j) return ex.json(http::status::bad_request, json_error("frequency_hz: a number in 100 ... 1e7 Hz"));
    return ex.json(http::status::ok, j->dump() + "\n");
  }

  /// /api/logbook?from=&to=&ship=&format=json|csv: times in s UTC; default the last 12 h. The query
  /// runs off the io thread (a 12 h query is ~10 ms; the server's worker), the answer is written back.
  Answer logbook(Exchange& ex) {
    const Logbook* book = hub.logbook;
    if (!book) return ex.json(http::status::service_unavailable, json_error("no logbook configured"));
    auto number = [&](const char* key, double fallback) -> std::optional<double> {
      auto it = ex.query.find(key);
      if (it == ex.query.end()) return fallback;
      char* end = nullptr;
      const double x = std::strtod(it->second.c_str(), &end);
      if (it->second.empty() || end != it->second.c_str() + it->second.size() || !std::isfinite(x)) return std::nullopt;
      return x;
    };
    const auto to = number("to", ex.now_s);
    const auto from = number("from", to ? *to - 12 * 3600.0 : 0.0);
    if (!from || !to || *to < *from || *to - *from > 48 * 3600.0)
      return ex.json(http::status::bad_request, json_error("from, to: seconds since 1970 (UTC), from <= to, at most 48 h apart"));
    std::string format = "json";
    if (auto it = ex.query.find("format"); it != ex.query.end()) format = it->second;
    if (format != "json" && format != "csv") return ex.json(http::status::bad_request, json_error("format: json or csv"));
    const std::string ship = ex.query.count("ship") ? ex.feed->hub().ship_id : std::string();
    Answer a;
    a.kind = Answer::Kind::deferred;
    a.work = [book, f = *from, t = *to, ship, format, v = ex.version, ka = ex.keep_alive, cors = ex.cors_origin] {
      auto rows = book->query(f, t, ship);
      std::string body = format == "csv" ? render_logbook_csv(rows) : render_logbook_json(rows);
      return make_response(http::status::ok, format == "csv" ? "text/csv; charset=utf-8" : "application/json", std::move(body), v,
                           ka, cors);
    };
    return a;
  }

  Answer asset(Exchange& ex) {
    const WebAsset* a = lookup_asset(ex.path);
    if (!a) return ex.text(http::status::not_found, "not found\n");
    return ex.reply(http::status::ok, std::string(a->content_type), std::string(a->body), "no-cache");
  }

  /// The consoles of every ship together: the counters belong to this HTTP server.
  std::string console_metrics() const {
    ConsoleCounters c;
    for (const auto& f : *feeds) {
      const auto& n = f->counters();
      c.clients += n.clients;
      c.clients_total += n.clients_total;
      c.clients_dropped += n.clients_dropped;
      c.frames_sent += n.frames_sent;
      c.frames_dropped += n.frames_dropped;
      c.bytes_sent += n.bytes_sent;
      c.messages_in += n.messages_in;
      c.messages_rejected += n.messages_rejected;
      c.max_queue_depth = std::max(c.max_queue_depth, n.max_queue_depth);
    }
    std::string m;
    auto line = [&](const char* name, const char* type, const char* help, std::uint64_t value) {
      m += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n" + name + " " +
           std::to_string(value) + "\n";
    };
    line("echotwin_console_clients", "gauge", "Connected browser consoles (/ws).", c.clients);
    line("echotwin_console_clients_total", "counter", "Browser consoles that connected.", c.clients_total);
    line("echotwin_console_clients_dropped_total", "counter", "Consoles disconnected for not reading.", c.clients_dropped);
    line("echotwin_console_frames_sent_total", "counter", "Ping frames written to consoles, summed over consoles.", c.frames_sent);
    line("echotwin_console_frames_dropped_total", "counter", "Ping frames slow consoles lost from their queues.", c.frames_dropped);
    line("echotwin_console_bytes_sent_total", "counter", "Bytes written to consoles.", c.bytes_sent);
    line("echotwin_console_messages_total", "counter", "Messages received from consoles.", c.messages_in);
    line("echotwin_console_messages_rejected_total", "counter", "Console messages refused (malformed, unknown, no rights).",
         c.messages_rejected);
    line("echotwin_console_queue_depth_max", "gauge", "Deepest console send queue seen (messages).", c.max_queue_depth);
    const auto& h = counters;
    line("echotwin_http_host_refused_total", "counter", "Requests refused for a Host that is not ours (DNS rebinding).",
         h.host_refused);
    line("echotwin_http_origin_refused_total", "counter", "WebSocket, PUT, POST and preflights refused for a foreign Origin.",
         h.origin_refused);
    line("echotwin_http_content_type_refused_total", "counter", "JSON bodies refused for not saying application/json.",
         h.content_type_refused);
    line("echotwin_http_preflights_total", "counter", "CORS preflights answered for an allowed origin.", h.preflights);
    const auto& g = *gate;
    line("echotwin_connections_open", "gauge", "TCP connections open on every port of the daemon.", g.open());
    line("echotwin_connections_max", "gauge", "The daemon's connection limit (limits.max_connections).", g.max_connections());
    line("echotwin_connections_refused_global_total", "counter", "Connections refused over limits.max_connections.",
         g.refused_global);
    line("echotwin_connections_refused_per_address_total", "counter",
         "Connections refused over limits.max_connections_per_address.", g.refused_per_address);
    line("echotwin_accept_errors_total", "counter", "Accepts that failed for want of descriptors (EMFILE, ENFILE).",
         g.accept_errors);
    line("echotwin_connections_shed_total", "counter", "Connections shed on the reserved descriptor.", g.shed);
    line("echotwin_auth_failures_total", "counter", "Wrong control tokens presented (every port).", g.tokens.failures_total);
    line("echotwin_auth_lockouts_total", "counter", "Wrong-token lock-outs of a client address begun.", g.tokens.lockouts);
    line("echotwin_auth_refused_locked_total", "counter", "Token attempts refused unchecked during a lock-out.",
         g.tokens.refused_locked);
    return m;
  }

  Hub& hub;
  std::shared_ptr<const ConsoleFeeds> feeds;
  std::shared_ptr<ConsoleFeed> feed;  ///< ship 0's, the default of every ?ship= route
  OriginPolicy origins;
  std::shared_ptr<ConnectionGate> gate;
  HttpCounters counters;
  std::vector<HttpRoute> routes;
  std::vector<Handler> handlers;  ///< routes[i]'s
};

HttpApi::HttpApi(asio::io_context& io, Hub& hub, ControlPolicy policy, HttpOptions options)
    : core_(std::make_shared<Core>(io, hub, policy, std::move(options))) {}
HttpApi::~HttpApi() = default;
const std::vector<HttpRoute>& HttpApi::routes() const { return core_->routes; }

HttpResponse HttpApi::handle_request(const HttpRequest& request, const std::string& peer) {
  unsigned wrong_tokens = 0;
  Answer a = core_->answer(request, peer, wrong_tokens);
  switch (a.kind) {
    case Answer::Kind::respond: return std::move(*a.response);
    case Answer::Kind::deferred: return std::move(*a.work());
    case Answer::Kind::websocket: break;
  }
  auto res = make_response(http::status::switching_protocols, "text/plain", {}, request.version(), true);
  return std::move(*res);
}

namespace {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, std::shared_ptr<HttpApi::Core> core, std::shared_ptr<void> slot, asio::thread_pool* worker)
      : stream_(std::move(socket)), core_(std::move(core)), slot_(std::move(slot)), worker_(worker) {
    beast::error_code ec;
    const auto peer = stream_.socket().remote_endpoint(ec);
    if (!ec) peer_ = peer.address().to_string();
  }
  void start() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(max_header_bytes);
    parser_->body_limit(max_body_bytes);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec == http::error::end_of_stream || ec == asio::error::operation_aborted || ec == beast::error::timeout) {
        self->shutdown();
        return;
      }
      if (ec == http::error::body_limit) {
        self->write(make_response(http::status::payload_too_large, "text/plain", "request body over 65536 bytes\n", 11, false));
        return;
      }
      if (ec == http::error::header_limit) {
        self->write(make_response(http::status::request_header_fields_too_large, "text/plain",
                                  "request header over 8192 bytes\n", 11, false));
        return;
      }
      if (ec) {
        // Malformed: answer 400 and close.
        self->write(make_response(http::status::bad_request, "text/plain", "bad request: " + ec.message() + "\n", 11, false));
        return;
      }
      self->handle(self->parser_->release());
    });
  }

  void handle(HttpRequest req) {
    Answer a = core_->answer(req, peer_, wrong_tokens_);
    switch (a.kind) {
      case Answer::Kind::respond:
        write(a.response);
        return;
      case Answer::Kind::websocket:
        beast::get_lowest_layer(stream_).expires_never();
        a.feed->accept(std::move(stream_), std::move(req), std::move(a.access), std::move(slot_));
        return;
      case Answer::Kind::deferred:
        asio::post(*worker_, [self = shared_from_this(), work = std::move(a.work)] {
          auto res = work();
          asio::post(self->stream_.get_executor(), [self, res = std::move(res)] { self->write(res); });
        });
        return;
    }
  }

  void write(const std::shared_ptr<HttpResponse>& res) {
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec || !res->keep_alive()) {
        self->shutdown();
        return;
      }
      self->read();
    });
  }

  void shutdown() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.socket().close(ec);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_{16 * 1024};
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<HttpApi::Core> core_;
  std::shared_ptr<void> slot_;
  asio::thread_pool* worker_;  ///< owned by the server, which outlives every request it runs
  std::string peer_;           ///< the client's address (the token back-off's key)
  unsigned wrong_tokens_ = 0;  ///< on this connection
};

asio::ip::address bind_address(const Endpoint& at) {
  boost::system::error_code ec;
  auto addr = asio::ip::make_address(at.address == "localhost" ? "127.0.0.1" : at.address, ec);
  if (ec) throw std::runtime_error("bad address '" + at.address + "': " + ec.message());
  return addr;
}

/// What a connection over a limit reads before the close: a plain 503, not a bare reset.
const std::string http_refusal = [] {
  const std::string body = "busy: the daemon is at its connection limit\n";
  return "HTTP/1.1 503 Service Unavailable\r\nServer: echotwind\r\nContent-Type: text/plain\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\nConnection: close\r\nRetry-After: 5\r\n\r\n" + body;
}();

}  // namespace

struct HttpServer::Impl {
  Impl(asio::io_context& io, const Endpoint& at, Hub& hub, ControlPolicy policy, HttpOptions options)
      : api(io, hub, std::move(policy), std::move(options)),
        listener(io, tcp::endpoint(bind_address(at), at.port), api.core()->gate, "http", http_refusal),
        worker(std::make_unique<asio::thread_pool>(1)) {}
  HttpApi api;
  Listener listener;
  std::unique_ptr<asio::thread_pool> worker;  ///< slow queries (the logbook) off the io thread
};

HttpServer::HttpServer(asio::io_context& io, const Endpoint& at, Hub& hub, HttpOptions options)
    : impl_(std::make_unique<Impl>(io, at, hub,
                                   ControlPolicy{is_open_control_address(bind_address(at).to_string()), hub.control_token},
                                   std::move(options))) {
  const auto& policy = impl_->api.core()->feed->policy();
  if (access_name(policy) == "none")
    spdlog::warn("http {}: view-only: control needs control_token on any address but 127.0.0.1 and ::1, and none is "
                 "configured", bind_address(at).to_string());
}

HttpServer::~HttpServer() = default;
void HttpServer::start() {
  for (const auto& f : *impl_->api.core()->feeds) f->start();
  impl_->listener.start(
      [this](tcp::socket socket, std::shared_ptr<void> slot) {
        std::make_shared<HttpSession>(std::move(socket), impl_->api.core(), std::move(slot), impl_->worker.get())->start();
      },
      [this] { ++impl_->api.core()->hub.out.connections_refused; });
}
void HttpServer::stop() {
  impl_->listener.stop();
  for (const auto& f : *impl_->api.core()->feeds) f->stop();
  impl_->worker->stop();
}
tcp::endpoint HttpServer::local_endpoint() const { return impl_->listener.local_endpoint(); }

}  // namespace echotwin::server
