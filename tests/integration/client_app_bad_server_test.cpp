// throng-client against bad servers: a TCP server that answers with garbage, and a server
// that goes away mid-run and comes back on the same port. The client keeps running, says it
// is reconnecting, reconnects when a real server is there, and exits 0 when --seconds end.

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <random>
#include <thread>

#include "client_app_support.hpp"

namespace {

using namespace throng;
using namespace std::chrono_literals;
using test::ClientAppDir;
using test::SimServer;

// Accepts on 127.0.0.1 and answers every connection with 4 KiB of random bytes (the first
// four are a length prefix far over the frame cap), then closes it. Bounded: accept waits at
// most 50 ms at a time and the thread ends when the object goes.
class GarbageServer {
public:
  GarbageServer() {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    ok_ =
        ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0 && ::listen(fd_, 16) == 0;
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~GarbageServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] uint16_t port() const { return port_; }
  [[nodiscard]] int connections() const { return connections_; }

private:
  void run() {
    std::mt19937 rng(7);
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (c < 0) continue;
      ++connections_;
      std::vector<uint8_t> junk(4096);
      for (auto& b : junk) b = static_cast<uint8_t>(rng());
      junk[0] = junk[1] = junk[2] = junk[3] = 0xff;
      (void)::send(c, junk.data(), junk.size(), MSG_NOSIGNAL);
      ::close(c);
    }
  }
  int fd_ = -1;
  bool ok_ = false;
  uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::thread thread_;
};

std::vector<std::string> client_args(uint16_t port, const std::string& seconds) {
  return {"--server",   "127.0.0.1:" + std::to_string(port),
          "--headless", "--seconds",
          seconds,      "--fps",
          "10",         "--width",
          "160",        "--height",
          "90",         "--save-snapshot",
          "last.json"};
}

TEST(ClientAppBadServer, GarbageThenARealServerOnTheSamePort) {
  uint16_t port = 0;
  ClientAppDir dir;
  std::unique_ptr<test::ChildProcess> client;
  {
    GarbageServer garbage;
    ASSERT_TRUE(garbage.ok());
    port = garbage.port();
    client = test::start_client(client_args(port, "15"), dir);
    // It keeps coming back for more garbage: backing off and reconnecting.
    ASSERT_TRUE(test::wait_until([&] { return garbage.connections() >= 2; }, 10s))
        << "connections " << garbage.connections();
    client->drain();
  }
  std::string error;
  SimServer::Options so;
  so.port = port;
  so.agents = 50;
  auto server = SimServer::start(so, error);
  ASSERT_TRUE(server) << "restart on port " << port << ": " << error;
  const auto r = client->wait(60s);
  ASSERT_TRUE(r.exited) << r.output;  // no crash
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("connection: reconnecting"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("connection: streaming"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("connects 1,"), std::string::npos) << r.output;
  const auto saved = render::read_snapshot_file(dir.file("last.json"));
  EXPECT_EQ(saved.agents.size(), 50u);
}

TEST(ClientAppBadServer, AServerThatGoesAwayAndComesBack) {
  std::string error;
  SimServer::Options so;
  so.agents = 60;
  auto server = SimServer::start(so, error);
  ASSERT_TRUE(server) << error;
  const uint16_t port = server->port();
  ClientAppDir dir;
  auto client = test::start_client(client_args(port, "15"), dir);
  ASSERT_TRUE(
      client->wait_for_output("connection: streaming", std::chrono::steady_clock::now() + 20s))
      << client->output();
  std::this_thread::sleep_for(500ms);
  server.reset();  // gone mid-run: Bye(ShuttingDown), sockets closed
  ASSERT_TRUE(
      client->wait_for_output("connection: reconnecting", std::chrono::steady_clock::now() + 10s))
      << client->output();
  std::this_thread::sleep_for(500ms);
  so.port = port;
  so.agents = 40;  // another world: the client must show the new one
  server = SimServer::start(so, error);
  ASSERT_TRUE(server) << "restart on port " << port << ": " << error;
  const auto r = client->wait(60s);
  ASSERT_TRUE(r.exited) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("connects 2,"), std::string::npos) << r.output;
  const auto saved = render::read_snapshot_file(dir.file("last.json"));
  EXPECT_EQ(saved.agents.size(), 40u);
  EXPECT_EQ(test::differs_from_server(saved, *server, 0.35f), "");
}

}  // namespace
