#pragma once
// A small HTTP/1.1 server (Boost.Beast) on its own thread, for /metrics, /health, the
// spectator page and its WebSocket (issue 8).
//
// Requests are routed by method and exact path (the query string is not part of the path):
// GET and HEAD reach the handler registered for the path (HEAD gets GET's headers without
// the body), an unknown path is 404, any other method 405 with `Allow: GET, HEAD`. Handlers
// run on the server's thread, one at a time, and must be quick; an exception from one is a
// 500. Nothing here may block the caller's thread or stop the process:
//   - headers are limited (max_header_bytes; over it: 431) and no body is accepted (413);
//   - a request that does not parse gets 400, is counted, and its connection is closed;
//   - each read and write must finish within timeout_s, so a client that connects and sends
//     nothing (or reads nothing) is closed after it; kept-alive connections idle likewise;
//   - at most max_connections are open at once; one more is accepted and closed at once.
//
// Upgrade routes (the spectator page's WebSocket on the same port): a GET whose headers ask
// for a WebSocket (Connection: Upgrade, Upgrade: websocket) on a path registered with
// upgrade_route() is not answered here: the connection's socket and the parsed request go to
// the route's handler, on the server's thread, and the connection stops being this server's
// (it no longer counts in open_connections or against max_connections; HttpStats::upgrades
// counts them). The handler answers the upgrade itself (websocket::stream::async_accept
// takes the request). A plain GET of such a path gets 426 Upgrade Required. A client that
// sent bytes beyond the request before the answer breaks RFC 6455 §4.1 and gets 400.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>

#include "throng/sim/status.hpp"

namespace throng::ops {

struct HttpServerConfig {
  std::string bind_address = "127.0.0.1";  // loopback unless told otherwise
  uint16_t port = 0;                       // 0: any free port (port() says which)
  uint32_t max_connections = 32;
  double timeout_s = 10.0;  // per read and per write
  uint32_t max_header_bytes = 8192;
};

struct HttpRequest {
  std::string_view method;  // "GET" or "HEAD"
  std::string_view path;    // the target up to '?'
  std::string_view query;   // after '?', "" if none
};

struct HttpResponse {
  unsigned status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

using HttpHandler = std::function<HttpResponse(const HttpRequest&)>;
// Takes the connection over: the socket belongs to the HTTP server's io_context, with nothing
// pending on it; the handler may move it elsewhere (tcp::socket::release()).
using UpgradeHandler =
    std::function<void(boost::asio::ip::tcp::socket socket,
                       boost::beast::http::request<boost::beast::http::empty_body> request)>;

// Since start; read from any thread.
struct HttpStats {
  uint64_t connections = 0;           // accepted and served
  uint64_t rejected_connections = 0;  // closed at once: max_connections were open
  uint64_t requests = 0;              // answered, any status
  uint64_t bad_requests = 0;          // 400, 413, 431: did not parse or too large
  uint64_t not_found = 0;             // 404
  uint64_t bad_methods = 0;           // 405
  uint64_t timeouts = 0;              // connections closed for a read or write past timeout_s
  uint64_t handler_errors = 0;        // 500: a handler threw
  uint64_t upgrades = 0;              // connections handed to an upgrade route
  uint32_t open_connections = 0;
};

class HttpServer {
public:
  explicit HttpServer(HttpServerConfig config);
  ~HttpServer();  // stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Before start(): `path` must begin with '/' and not be routed already.
  sim::Status route(std::string path, HttpHandler handler);
  // Before start(): WebSocket upgrades on `path` go to `handler`; the same rules for `path`.
  sim::Status upgrade_route(std::string path, UpgradeHandler handler);

  // Binds, listens and starts the thread. Errors name the address and the reason ("address
  // already in use", "invalid address"); start() a second time is an error.
  sim::Status start();
  // Closes the listener and every connection, joins the thread. Idempotent.
  void stop();

  [[nodiscard]] uint16_t port() const;  // the bound port once started, else 0
  [[nodiscard]] const std::string& bind_address() const;
  [[nodiscard]] HttpStats stats() const;

  struct Impl;  // public only so the connection code in the .cpp can name it

private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace throng::ops
