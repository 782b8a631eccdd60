// The ops HTTP server over loopback: routing (GET, HEAD, 404, 405, query strings), keep-alive,
// refusals that keep the server serving (malformed request, body, huge header), the
// connection cap, the idle timeout, handler exceptions, and start-up errors. Clients are a
// Beast client and raw sockets, each with a bounded wait.

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "throng/ops/http_server.hpp"

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;
using throng::ops::HttpRequest;
using throng::ops::HttpResponse;
using throng::ops::HttpServer;
using throng::ops::HttpServerConfig;
using Clock = std::chrono::steady_clock;

constexpr auto kClientTimeout = std::chrono::seconds(5);

// A Beast client on one connection, each operation bounded by kClientTimeout.
class Client {
public:
  explicit Client(uint16_t port) : stream_(ioc_) {
    stream_.expires_after(kClientTimeout);
    stream_.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  }

  http::response<http::string_body> request(http::verb method, const std::string& target,
                                            bool keep_alive = true) {
    http::request<http::empty_body> req{method, target, 11};
    req.set(http::field::host, "127.0.0.1");
    req.keep_alive(keep_alive);
    stream_.expires_after(kClientTimeout);
    http::write(stream_, req);
    http::response_parser<http::string_body> parser;
    parser.skip(method == http::verb::head);  // a HEAD answer has Content-Length but no body
    http::read(stream_, buffer_, parser);
    return parser.release();
  }

private:
  asio::io_context ioc_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
};

http::response<http::string_body> get(uint16_t port, const std::string& target,
                                      http::verb method = http::verb::get) {
  Client client(port);
  return client.request(method, target, false);
}

// Sends raw bytes and returns everything the server writes until it closes (bounded wait).
struct RawReply {
  std::string text;
  bool closed = false;  // the server closed the connection within the wait
  double seconds = 0;   // until it did
};

RawReply raw_exchange(uint16_t port, const std::string& bytes,
                      std::chrono::milliseconds wait = std::chrono::milliseconds(5000)) {
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  const auto start = Clock::now();
  stream.expires_after(wait);
  if (!bytes.empty()) asio::write(stream, asio::buffer(bytes));
  RawReply reply;
  char chunk[4096];
  for (;;) {
    boost::system::error_code ec;
    const size_t n = stream.read_some(asio::buffer(chunk), ec);
    reply.text.append(chunk, n);
    if (ec) {
      reply.closed = ec == asio::error::eof || ec == asio::error::connection_reset;
      break;
    }
  }
  reply.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return reply;
}

std::unique_ptr<HttpServer> started_server(HttpServerConfig config = {}) {
  auto server = std::make_unique<HttpServer>(config);
  EXPECT_TRUE(server->route("/hello", [](const HttpRequest& r) {
    return HttpResponse{200, "text/plain", "hello " + std::string(r.query) + "\n"};
  }));
  EXPECT_TRUE(server->route("/boom", [](const HttpRequest&) -> HttpResponse {
    throw std::runtime_error("handler bug");
  }));
  const auto started = server->start();
  EXPECT_TRUE(started) << started.message;
  EXPECT_NE(server->port(), 0);
  return server;
}

// Polls a condition on the server's figures (the server thread updates them).
template <class F>
bool eventually(F condition) {
  for (int i = 0; i < 500; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

TEST(OpsHttp, GetRoutesByExactPathAndPassesTheQuery) {
  auto server = started_server();
  const auto res = get(server->port(), "/hello?name=x");
  EXPECT_EQ(res.result_int(), 200);
  EXPECT_EQ(res[http::field::content_type], "text/plain");
  EXPECT_EQ(res.body(), "hello name=x\n");
  EXPECT_EQ(get(server->port(), "/hello").body(), "hello \n");
  EXPECT_EQ(get(server->port(), "/hello/").result_int(), 404);
  EXPECT_EQ(get(server->port(), "/nope").result_int(), 404);
  EXPECT_EQ(server->stats().not_found, 2u);
}

TEST(OpsHttp, HeadHasGetsHeadersWithoutBody) {
  auto server = started_server();
  const auto res = get(server->port(), "/hello", http::verb::head);
  EXPECT_EQ(res.result_int(), 200);
  EXPECT_EQ(res[http::field::content_length], "7");  // "hello \n"
  EXPECT_TRUE(res.body().empty());
}

TEST(OpsHttp, OtherMethodsAre405WithAllow) {
  auto server = started_server();
  for (auto method : {http::verb::post, http::verb::put, http::verb::delete_}) {
    const auto res = get(server->port(), "/hello", method);
    EXPECT_EQ(res.result_int(), 405);
    EXPECT_EQ(res[http::field::allow], "GET, HEAD");
  }
  EXPECT_EQ(server->stats().bad_methods, 3u);
}

TEST(OpsHttp, KeepAliveServesSeveralRequestsOnOneConnection) {
  auto server = started_server();
  Client client(server->port());
  for (int i = 0; i < 3; ++i) {
    const auto res = client.request(http::verb::get, "/hello?" + std::to_string(i));
    EXPECT_EQ(res.body(), "hello " + std::to_string(i) + "\n");
    EXPECT_TRUE(res.keep_alive());
  }
  EXPECT_EQ(server->stats().connections, 1u);
}

TEST(OpsHttp, MalformedRequestIs400AndTheServerKeepsServing) {
  auto server = started_server();
  const RawReply reply = raw_exchange(server->port(), "GARBAGE\r\n\r\n");
  EXPECT_EQ(reply.text.rfind("HTTP/1.1 400", 0), 0u) << reply.text;
  EXPECT_TRUE(reply.closed);
  const RawReply binary = raw_exchange(server->port(), std::string("\x00\x01\x02\xff\r\n\r\n", 8));
  EXPECT_EQ(binary.text.rfind("HTTP/1.1 400", 0), 0u) << binary.text;
  EXPECT_EQ(server->stats().bad_requests, 2u);
  EXPECT_EQ(get(server->port(), "/hello").result_int(), 200);
}

TEST(OpsHttp, BodiesAndHugeHeadersAreRefused) {
  HttpServerConfig config;
  config.max_header_bytes = 1024;
  auto server = started_server(config);
  const RawReply body = raw_exchange(
      server->port(), "POST /hello HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello");
  EXPECT_EQ(body.text.rfind("HTTP/1.1 413", 0), 0u) << body.text;
  const RawReply chunked = raw_exchange(server->port(),
                                        "GET /hello HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: "
                                        "chunked\r\n\r\n5\r\nhello\r\n0\r\n\r\n");
  EXPECT_EQ(chunked.text.rfind("HTTP/1.1 413", 0), 0u) << chunked.text;
  const RawReply huge = raw_exchange(
      server->port(), "GET /hello HTTP/1.1\r\nX-Big: " + std::string(4000, 'a') + "\r\n\r\n");
  EXPECT_EQ(huge.text.rfind("HTTP/1.1 431", 0), 0u) << huge.text;
  EXPECT_EQ(server->stats().bad_requests, 3u);
  EXPECT_EQ(get(server->port(), "/hello").result_int(), 200);
}

TEST(OpsHttp, HandlerExceptionIs500) {
  auto server = started_server();
  EXPECT_EQ(get(server->port(), "/boom").result_int(), 500);
  EXPECT_EQ(server->stats().handler_errors, 1u);
  EXPECT_EQ(get(server->port(), "/hello").result_int(), 200);
}

TEST(OpsHttp, SilentClientIsClosedAfterTheTimeout) {
  HttpServerConfig config;
  config.timeout_s = 0.3;
  auto server = started_server(config);
  const RawReply reply = raw_exchange(server->port(), "");
  EXPECT_TRUE(reply.closed);
  EXPECT_TRUE(reply.text.empty());
  EXPECT_GE(reply.seconds, 0.2);
  EXPECT_LT(reply.seconds, 4.0);
  EXPECT_TRUE(eventually([&] { return server->stats().timeouts == 1; }));
  // A request sent halfway is cut off too.
  const RawReply half = raw_exchange(server->port(), "GET /hello HTTP/1.1\r\nHost:");
  EXPECT_TRUE(half.closed);
  EXPECT_LT(half.seconds, 4.0);
  EXPECT_EQ(get(server->port(), "/hello").result_int(), 200);
}

TEST(OpsHttp, ConnectionsOverTheCapAreClosedAtOnce) {
  HttpServerConfig config;
  config.max_connections = 2;
  config.timeout_s = 3.0;
  auto server = started_server(config);
  asio::io_context ioc;
  std::vector<std::unique_ptr<tcp::socket>> held;
  for (int i = 0; i < 2; ++i) {
    held.push_back(std::make_unique<tcp::socket>(ioc));
    held.back()->connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server->port()));
  }
  ASSERT_TRUE(eventually([&] { return server->stats().open_connections == 2; }));
  const RawReply extra = raw_exchange(server->port(), "");
  EXPECT_TRUE(extra.closed);
  EXPECT_LT(extra.seconds, 2.0);  // well before the 3 s timeout: refused, not timed out
  EXPECT_EQ(server->stats().rejected_connections, 1u);
  held.clear();  // the held ones close; a new client is served again
  ASSERT_TRUE(eventually([&] { return server->stats().open_connections == 0; }));
  EXPECT_EQ(get(server->port(), "/hello").result_int(), 200);
}

TEST(OpsHttp, PortInUseIsAnErrorNamingTheAddress) {
  auto first = started_server();
  HttpServerConfig config;
  config.port = first->port();
  HttpServer second(config);
  const auto started = second.start();
  ASSERT_FALSE(started.ok());
  EXPECT_NE(started.message.find("127.0.0.1:" + std::to_string(first->port())), std::string::npos)
      << started.message;
  EXPECT_NE(started.message.find("in use"), std::string::npos) << started.message;
  EXPECT_EQ(get(first->port(), "/hello").result_int(), 200);
}

TEST(OpsHttp, BadAddressAndMisuseAreErrors) {
  HttpServerConfig config;
  config.bind_address = "not-an-address";
  HttpServer bad(config);
  const auto started = bad.start();
  ASSERT_FALSE(started.ok());
  EXPECT_NE(started.message.find("invalid address"), std::string::npos) << started.message;

  HttpServer server(HttpServerConfig{});
  EXPECT_FALSE(server.route("metrics", [](const HttpRequest&) { return HttpResponse{}; }));
  EXPECT_FALSE(server.route("/x", nullptr));
  EXPECT_TRUE(server.route("/x", [](const HttpRequest&) { return HttpResponse{}; }));
  EXPECT_FALSE(server.route("/x", [](const HttpRequest&) { return HttpResponse{}; }));
  ASSERT_TRUE(server.start());
  EXPECT_FALSE(server.route("/y", [](const HttpRequest&) { return HttpResponse{}; }));
  EXPECT_FALSE(server.start());
  server.stop();
  server.stop();  // idempotent
}

TEST(OpsHttp, StopWithOpenConnectionsReturnsPromptly) {
  HttpServerConfig config;
  config.timeout_s = 30;
  auto server = started_server(config);
  asio::io_context ioc;
  tcp::socket idle(ioc);
  idle.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server->port()));
  ASSERT_TRUE(eventually([&] { return server->stats().open_connections == 1; }));
  const auto start = Clock::now();
  server.reset();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 2.0);
}

}  // namespace
