// HTTP (Boost.Beast): /metrics and /api/state. One request at a time per connection, bounded
// request size, a read timeout, and an error status for anything else.

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <spdlog/spdlog.h>

#include "server/net.hpp"

namespace echotwin::server {

namespace beast = boost::beast;
namespace http = beast::http;

namespace {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, Hub& hub) : stream_(std::move(socket)), hub_(hub) {}
  void start() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(64 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec == http::error::end_of_stream || ec == asio::error::operation_aborted || ec == beast::error::timeout) {
        self->shutdown();
        return;
      }
      if (ec) {
        // Malformed or oversized: answer 400 and close.
        self->respond_error(http::status::bad_request, "bad request: " + ec.message() + "\n", 11, false);
        return;
      }
      self->handle(self->parser_->release());
    });
  }

  void handle(const http::request<http::string_body>& req) {
    ++hub_.out.http_requests;
    const double now = wall_clock_s();
    const std::string target(req.target());
    const auto path = target.substr(0, target.find('?'));
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      respond_error(http::status::method_not_allowed, "method not allowed\n", req.version(), req.keep_alive());
      return;
    }
    if (path == "/metrics") {
      respond(http::status::ok, "text/plain; version=0.0.4", render_metrics(hub_, now), req.version(), req.keep_alive());
    } else if (path == "/api/state") {
      respond(http::status::ok, "application/json", render_state_json(hub_, now), req.version(), req.keep_alive());
    } else {
      respond_error(http::status::not_found, "not found\n", req.version(), req.keep_alive());
    }
  }

  void respond_error(http::status st, std::string body, unsigned version, bool keep_alive) {
    respond(st, "text/plain", std::move(body), version, keep_alive);
  }

  void respond(http::status st, const char* type, std::string body, unsigned version, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(st, version);
    res->set(http::field::server, "echotwind");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(keep_alive);
    res->body() = std::move(body);
    res->prepare_payload();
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
  Hub& hub_;
};

}  // namespace

struct HttpServer::Impl {
  Impl(asio::io_context& io, Hub& hub) : acceptor(io), hub(hub) {}
  void accept() {
    acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
      if (ec == asio::error::operation_aborted) return;
      if (!ec) std::make_shared<HttpSession>(std::move(socket), hub)->start();
      accept();
    });
  }
  tcp::acceptor acceptor;
  Hub& hub;
};

HttpServer::HttpServer(asio::io_context& io, const Endpoint& at, Hub& hub) : impl_(std::make_unique<Impl>(io, hub)) {
  boost::system::error_code ec;
  auto addr = asio::ip::make_address(at.address == "localhost" ? "127.0.0.1" : at.address, ec);
  if (ec) throw std::runtime_error("bad address '" + at.address + "': " + ec.message());
  const tcp::endpoint ep(addr, at.port);
  impl_->acceptor.open(ep.protocol());
  impl_->acceptor.set_option(tcp::acceptor::reuse_address(true));
  impl_->acceptor.bind(ep);
  impl_->acceptor.listen();
}

HttpServer::~HttpServer() = default;
void HttpServer::start() { impl_->accept(); }
void HttpServer::stop() {
  boost::system::error_code ec;
  impl_->acceptor.close(ec);
}
tcp::endpoint HttpServer::local_endpoint() const { return impl_->acceptor.local_endpoint(); }

}  // namespace echotwin::server
