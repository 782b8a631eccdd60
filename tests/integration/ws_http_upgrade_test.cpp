// ops::HttpServer's upgrade routes (http_server.hpp): a WebSocket upgrade on such a path hands
// the connection to its handler, which then owns it; plain requests there get 426; the
// ordinary routes beside it answer as before. Raw sockets on 127.0.0.1, bounded waits.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <boost/asio/buffer.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/tcp_stream.hpp>

#include "throng/ops/http_server.hpp"

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
using tcp = asio::ip::tcp;
using namespace std::chrono_literals;

constexpr const char* kUpgrade =
    "GET /ws?room=1 HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: Upgrade\r\n"
    "Upgrade: websocket\r\nSec-WebSocket-Version: 13\r\n"
    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n";

// Sends `bytes`, returns what comes back until the server closes (at most 5 s).
std::string exchange(uint16_t port, const std::string& bytes) {
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  stream.expires_after(5s);
  asio::write(stream, asio::buffer(bytes));
  std::string text;
  char chunk[4096];
  for (;;) {
    boost::system::error_code ec;
    const size_t n = stream.read_some(asio::buffer(chunk), ec);
    text.append(chunk, n);
    if (ec) break;
  }
  return text;
}

template <class F>
bool eventually(F condition) {
  for (int i = 0; i < 300; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return condition();
}

class HttpUpgradeTest : public ::testing::Test {
protected:
  void SetUp() override {
    throng::ops::HttpServerConfig config;
    config.bind_address = "127.0.0.1";
    config.max_connections = 2;
    server_ = std::make_unique<throng::ops::HttpServer>(config);
    ASSERT_TRUE(server_->route("/health", [](const throng::ops::HttpRequest&) {
      return throng::ops::HttpResponse{200, "text/plain", "ok\n"};
    }));
    // The handler owns the connection: it writes a line of its own and closes it.
    ASSERT_TRUE(server_->upgrade_route(
        "/ws", [this](tcp::socket socket,
                      boost::beast::http::request<boost::beast::http::empty_body> request) {
          {
            const std::lock_guard lock(mutex_);
            target_ = std::string(request.target());
          }
          ++handed_;  // before the client can see the answer
          boost::system::error_code ec;
          asio::write(socket, asio::buffer(std::string("handed over\n")), ec);
          socket.shutdown(tcp::socket::shutdown_both, ec);
          socket.close(ec);
        }));
    ASSERT_TRUE(server_->start());
  }
  std::unique_ptr<throng::ops::HttpServer> server_;
  std::mutex mutex_;
  std::string target_;
  std::atomic<int> handed_{0};
};

TEST_F(HttpUpgradeTest, AnUpgradeHandsTheConnectionOver) {
  EXPECT_EQ(exchange(server_->port(), kUpgrade), "handed over\n");
  EXPECT_EQ(handed_.load(), 1);
  {
    const std::lock_guard lock(mutex_);
    EXPECT_EQ(target_, "/ws?room=1");
  }
  EXPECT_EQ(server_->stats().upgrades, 1u);
  EXPECT_EQ(server_->stats().requests, 0u) << "an upgrade is not answered by the HTTP server";
  // It no longer counts as one of the HTTP server's connections (max_connections is 2).
  EXPECT_TRUE(eventually([&] { return server_->stats().open_connections == 0; }));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(exchange(server_->port(), kUpgrade), "handed over\n");
  EXPECT_EQ(handed_.load(), 4);
}

TEST_F(HttpUpgradeTest, PlainGetOfAnUpgradePathIs426) {
  const std::string reply =
      exchange(server_->port(), "GET /ws HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(reply.rfind("HTTP/1.1 426", 0), 0u) << reply;
  EXPECT_NE(reply.find("Upgrade: websocket"), std::string::npos) << reply;
  EXPECT_EQ(handed_.load(), 0);
}

TEST_F(HttpUpgradeTest, OrdinaryRoutesAnswerAsBefore) {
  const std::string reply =
      exchange(server_->port(), "GET /health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(reply.rfind("HTTP/1.1 200", 0), 0u) << reply;
  EXPECT_NE(reply.find("\r\n\r\nok\n"), std::string::npos) << reply;
  // An upgrade asked of a plain route is just a GET there.
  const std::string up = exchange(server_->port(),
                                  "GET /health HTTP/1.1\r\nHost: x\r\nConnection: Upgrade, "
                                  "close\r\nUpgrade: websocket\r\n\r\n");
  EXPECT_EQ(up.rfind("HTTP/1.1 200", 0), 0u) << up;
  EXPECT_EQ(handed_.load(), 0);
}

TEST_F(HttpUpgradeTest, BytesBeforeTheAnswerAreRefused) {
  const std::string reply = exchange(server_->port(), std::string(kUpgrade) + "early");
  EXPECT_EQ(reply.rfind("HTTP/1.1 400", 0), 0u) << reply;
  EXPECT_EQ(handed_.load(), 0);
}

TEST(HttpUpgradeRoutes, PathsAreUniqueAcrossBothKinds) {
  throng::ops::HttpServer server({});
  const auto plain = [](const throng::ops::HttpRequest&) { return throng::ops::HttpResponse{}; };
  const auto upgrade = [](tcp::socket,
                          boost::beast::http::request<boost::beast::http::empty_body>) {};
  EXPECT_TRUE(server.route("/a", plain));
  EXPECT_FALSE(server.upgrade_route("/a", upgrade));
  EXPECT_TRUE(server.upgrade_route("/b", upgrade));
  EXPECT_FALSE(server.route("/b", plain));
  EXPECT_FALSE(server.upgrade_route("/b", upgrade));
  EXPECT_FALSE(server.upgrade_route("c", upgrade));
  EXPECT_FALSE(server.upgrade_route("/d", nullptr));
}

}  // namespace
