#include "throng/ops/http_server.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <exception>
#include <optional>
#include <thread>
#include <unordered_map>
#include <utility>

#include <spdlog/spdlog.h>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

namespace throng::ops {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;
using boost::system::error_code;

// Everything the connections share. Declaration order matters for shutdown: the io_context
// is destroyed first (its pending handlers own the sessions, whose destructors update the
// counters below), so the counters are declared before it.
struct HttpServer::Impl {
  HttpServerConfig config;
  std::unordered_map<std::string, HttpHandler> routes;             // read-only once started
  std::unordered_map<std::string, UpgradeHandler> upgrade_routes;  // likewise

  std::atomic<uint64_t> connections{0}, rejected{0}, requests{0}, bad_requests{0}, not_found{0},
      bad_methods{0}, timeouts{0}, handler_errors{0}, upgrades{0};
  std::atomic<uint32_t> open{0};

  asio::io_context ioc{1};
  std::optional<tcp::acceptor> acceptor;
  std::optional<asio::steady_timer> accept_retry;
  std::thread thread;
  uint16_t port = 0;
  bool started = false;

  [[nodiscard]] std::chrono::steady_clock::duration timeout() const {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(config.timeout_s));
  }
  void accept();
};

namespace {

sim::Status failure(std::string message) {
  return sim::Status::error(sim::ErrorCode::InvalidArgument, std::move(message));
}

// One TCP connection: read a request, answer it, and again while the client keeps it alive.
class Session : public std::enable_shared_from_this<Session> {
public:
  Session(tcp::socket socket, HttpServer::Impl& server)
      : stream_(std::move(socket)),
        buffer_(2 * static_cast<size_t>(server.config.max_header_bytes)),
        server_(server) {}
  ~Session() { server_.open.fetch_sub(1, std::memory_order_relaxed); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void start() { read(); }

private:
  void read() {
    parser_.emplace();
    parser_->header_limit(server_.config.max_header_bytes);
    parser_->body_limit(0);
    stream_.expires_after(server_.timeout());
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&Session::on_read, shared_from_this()));
  }

  void on_read(error_code ec, size_t /*bytes*/) {
    if (ec == http::error::end_of_stream) return close();  // the client is done
    if (ec == beast::error::timeout) {
      server_.timeouts.fetch_add(1, std::memory_order_relaxed);
      return;  // tcp_stream closed the socket
    }
    if (ec == http::error::partial_message) return close();  // the client left mid-request
    if (ec) {
      if (ec.category() != http::make_error_code(http::error::bad_target).category()) {
        return close();  // a socket error: nobody to answer
      }
      // The bytes are not a request we accept. The parser cannot resume after an error,
      // so the answer closes the connection.
      server_.bad_requests.fetch_add(1, std::memory_order_relaxed);
      if (ec == http::error::unexpected_body || ec == http::error::body_limit) {
        return respond(413, "request bodies are not accepted\n", false, false, 11);
      }
      if (ec == http::error::header_limit || ec == http::error::buffer_overflow) {
        return respond(431, "request header too large\n", false, false, 11);
      }
      return respond(400, "bad request: " + ec.message() + "\n", false, false, 11);
    }
    dispatch(parser_->get());
  }

  void dispatch(const http::request<http::empty_body>& request) {
    const unsigned version = request.version();
    const bool keep_alive = request.keep_alive();
    const bool head = request.method() == http::verb::head;
    if (request.method() != http::verb::get && !head) {
      server_.bad_methods.fetch_add(1, std::memory_order_relaxed);
      return respond(405, "method not allowed\n", keep_alive, false, version, true);
    }
    if (const auto up = upgrade_route(request); up != server_.upgrade_routes.end()) {
      if (!beast::websocket::is_upgrade(request)) {
        return respond(426, "this path takes a WebSocket upgrade\n", keep_alive, head, version,
                       false, "text/plain; charset=utf-8", true);
      }
      if (buffer_.size() != 0) {  // bytes after the request, before our answer: not a client
        server_.bad_requests.fetch_add(1, std::memory_order_relaxed);
        return respond(400, "bad request: data before the upgrade was answered\n", false, false,
                       version);
      }
      return hand_over(up->second);
    }
    const auto raw_target = request.target();
    const std::string_view target{raw_target.data(), raw_target.size()};
    const size_t question = target.find('?');
    HttpRequest info;
    info.method = head ? "HEAD" : "GET";
    info.path = target.substr(0, question);
    info.query =
        question == std::string_view::npos ? std::string_view{} : target.substr(question + 1);
    const auto route = server_.routes.find(std::string(info.path));
    if (route == server_.routes.end()) {
      server_.not_found.fetch_add(1, std::memory_order_relaxed);
      return respond(404, "not found\n", keep_alive, head, version);
    }
    HttpResponse answer;
    try {
      answer = route->second(info);
    } catch (const std::exception& e) {
      server_.handler_errors.fetch_add(1, std::memory_order_relaxed);
      spdlog::warn("http: handler for {} failed: {}", info.path, e.what());
      answer = HttpResponse{500, "text/plain; charset=utf-8", "internal error\n"};
    }
    respond(answer.status, std::move(answer.body), keep_alive, head, version, false,
            answer.content_type);
  }

  [[nodiscard]] std::unordered_map<std::string, UpgradeHandler>::const_iterator upgrade_route(
      const http::request<http::empty_body>& request) const {
    const auto raw_target = request.target();
    const std::string_view target{raw_target.data(), raw_target.size()};
    return server_.upgrade_routes.find(std::string(target.substr(0, target.find('?'))));
  }

  // The connection leaves this server: it no longer counts as open from here on.
  void hand_over(const UpgradeHandler& handler) {
    server_.upgrades.fetch_add(1, std::memory_order_relaxed);
    auto request = parser_->release();
    tcp::socket socket = stream_.release_socket();
    try {
      handler(std::move(socket), std::move(request));
    } catch (const std::exception& e) {
      server_.handler_errors.fetch_add(1, std::memory_order_relaxed);
      spdlog::warn("http: upgrade handler failed: {}", e.what());
    }
  }

  void respond(unsigned status, std::string body, bool keep_alive, bool head, unsigned version,
               bool allow_header = false,
               const std::string& content_type = "text/plain; charset=utf-8",
               bool upgrade_header = false) {
    server_.requests.fetch_add(1, std::memory_order_relaxed);
    response_ = {};
    response_.version(version);
    response_.result(status);
    response_.set(http::field::server, "throng");
    response_.set(http::field::content_type, content_type);
    if (allow_header) response_.set(http::field::allow, "GET, HEAD");
    if (upgrade_header) response_.set(http::field::upgrade, "websocket");
    response_.keep_alive(keep_alive);
    response_.body() = std::move(body);
    response_.prepare_payload();
    // HEAD: the same headers, Content-Length included, and no body.
    if (head) response_.body().clear();
    stream_.expires_after(server_.timeout());
    http::async_write(stream_, response_,
                      beast::bind_front_handler(&Session::on_write, shared_from_this()));
  }

  void on_write(error_code ec, size_t /*bytes*/) {
    if (ec == beast::error::timeout) {
      server_.timeouts.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (ec) return close();
    if (!response_.keep_alive()) return linger();
    read();
  }

  // Closing a socket that still holds unread bytes (the rest of a refused request) makes the
  // kernel send a reset, which can destroy the answer before the client reads it. So: end our
  // side, then read and discard what the client still sends, for a short while and a bounded
  // amount, and only then close (a "lingering close", as web servers do).
  void linger() {
    error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream_.expires_after(
        std::min(server_.timeout(), std::chrono::steady_clock::duration(std::chrono::seconds(1))));
    drain();
  }

  void drain() {
    stream_.async_read_some(asio::buffer(scratch_),
                            [self = shared_from_this()](error_code ec, size_t bytes) {
                              self->drained_ += bytes;
                              if (ec || self->drained_ > kMaxDrainBytes) return self->close();
                              self->drain();
                            });
  }

  void close() {
    error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
  }

  static constexpr size_t kMaxDrainBytes = 64 * 1024;

  beast::tcp_stream stream_;
  std::array<char, 4096> scratch_{};
  size_t drained_ = 0;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  http::response<http::string_body> response_;
  HttpServer::Impl& server_;
};

}  // namespace

void HttpServer::Impl::accept() {
  acceptor->async_accept([this](error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;  // stopping
    if (ec) {
      // Out of descriptors and the like: try again shortly instead of spinning.
      spdlog::warn("http: accept failed: {}", ec.message());
      accept_retry->expires_after(std::chrono::milliseconds(100));
      accept_retry->async_wait([this](error_code wait_ec) {
        if (!wait_ec) accept();
      });
      return;
    }
    if (open.load(std::memory_order_relaxed) >= config.max_connections) {
      rejected.fetch_add(1, std::memory_order_relaxed);
      error_code ignored;
      socket.close(ignored);
    } else {
      open.fetch_add(1, std::memory_order_relaxed);
      connections.fetch_add(1, std::memory_order_relaxed);
      std::make_shared<Session>(std::move(socket), *this)->start();
    }
    accept();
  });
}

HttpServer::HttpServer(HttpServerConfig config) : impl_(std::make_unique<Impl>()) {
  impl_->config = std::move(config);
}

HttpServer::~HttpServer() {
  stop();
}

sim::Status HttpServer::route(std::string path, HttpHandler handler) {
  if (impl_->started) return failure("http: routes must be added before start()");
  if (path.empty() || path.front() != '/') {
    return failure("http: route '" + path + "' does not begin with '/'");
  }
  if (!handler) return failure("http: route " + path + " has no handler");
  if (impl_->upgrade_routes.contains(path) ||
      !impl_->routes.emplace(path, std::move(handler)).second) {
    return failure("http: route " + path + " already exists");
  }
  return sim::Status::success();
}

sim::Status HttpServer::upgrade_route(std::string path, UpgradeHandler handler) {
  if (impl_->started) return failure("http: routes must be added before start()");
  if (path.empty() || path.front() != '/') {
    return failure("http: route '" + path + "' does not begin with '/'");
  }
  if (!handler) return failure("http: route " + path + " has no handler");
  if (impl_->routes.contains(path) ||
      !impl_->upgrade_routes.emplace(path, std::move(handler)).second) {
    return failure("http: route " + path + " already exists");
  }
  return sim::Status::success();
}

sim::Status HttpServer::start() {
  Impl& s = *impl_;
  if (s.started) return failure("http: already started");
  if (s.config.max_connections == 0 || !(s.config.timeout_s > 0.0) ||
      s.config.max_header_bytes < 256) {
    return failure(
        "http: max_connections and timeout_s must be positive, max_header_bytes "
        ">= 256");
  }
  const std::string where = s.config.bind_address + ":" + std::to_string(s.config.port);
  error_code ec;
  const auto address = asio::ip::make_address(s.config.bind_address, ec);
  if (ec) return failure("cannot listen on " + where + ": invalid address");
  tcp::acceptor acceptor(s.ioc);
  const tcp::endpoint endpoint{address, s.config.port};
  acceptor.open(endpoint.protocol(), ec);
  // reuse_address: a restart may bind while old connections sit in TIME_WAIT; on Linux it
  // still refuses a port that another socket listens on.
  if (!ec) acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return failure("cannot listen on " + where + ": " + ec.message());
  s.port = acceptor.local_endpoint(ec).port();
  s.acceptor.emplace(std::move(acceptor));
  s.accept_retry.emplace(s.ioc);
  s.started = true;
  s.accept();
  s.thread = std::thread([&s] {
    // Handlers catch their own exceptions; this is the last line of defence.
    for (;;) {
      try {
        s.ioc.run();
        return;
      } catch (const std::exception& e) {
        spdlog::error("http: unexpected error: {}", e.what());
      }
    }
  });
  return sim::Status::success();
}

void HttpServer::stop() {
  Impl& s = *impl_;
  if (!s.thread.joinable()) return;
  // Stopping the io_context abandons every pending operation; the sessions they own are
  // destroyed (closing their sockets) with the io_context, or at the latest with this object.
  s.ioc.stop();
  s.thread.join();
  error_code ignored;
  if (s.acceptor) s.acceptor->close(ignored);
}

uint16_t HttpServer::port() const {
  return impl_->port;
}

const std::string& HttpServer::bind_address() const {
  return impl_->config.bind_address;
}

HttpStats HttpServer::stats() const {
  const Impl& s = *impl_;
  HttpStats out;
  out.connections = s.connections.load(std::memory_order_relaxed);
  out.rejected_connections = s.rejected.load(std::memory_order_relaxed);
  out.requests = s.requests.load(std::memory_order_relaxed);
  out.bad_requests = s.bad_requests.load(std::memory_order_relaxed);
  out.not_found = s.not_found.load(std::memory_order_relaxed);
  out.bad_methods = s.bad_methods.load(std::memory_order_relaxed);
  out.timeouts = s.timeouts.load(std::memory_order_relaxed);
  out.handler_errors = s.handler_errors.load(std::memory_order_relaxed);
  out.upgrades = s.upgrades.load(std::memory_order_relaxed);
  out.open_connections = s.open.load(std::memory_order_relaxed);
  return out;
}

}  // namespace throng::ops
