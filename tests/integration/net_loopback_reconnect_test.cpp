// Reconnect: the server goes away (Bye ShuttingDown) and comes back on the same port; the
// client backs off, reconnects and streams the new server's world.

#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "net_loopback_compare.hpp"
#include "net_loopback_harness.hpp"
#include "throng/client/session.hpp"

namespace {

using namespace std::chrono_literals;
using throng::client::ClientConfig;
using throng::client::ConnectionState;
using throng::client::Session;
using throng::test::IoThread;
using throng::test::SimServer;
using throng::test::wait_until;

TEST(NetReconnect, ClientComesBackAfterAServerRestart) {
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  const uint16_t port = server->port();
  IoThread io;
  ClientConfig cfg;
  cfg.port = port;
  cfg.reconnect_min_s = 0.1;
  cfg.reconnect_max_s = 0.4;
  cfg.seed = 5;
  Session s(io.io(), cfg);
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 10; }, 10s)) << s.reason();
  const auto first_session = s.welcome()->session_id;

  server.reset();  // Bye(ShuttingDown), sockets closed
  ASSERT_TRUE(wait_until(
      [&] {
        return s.state() == ConnectionState::Backoff || s.state() == ConnectionState::Connecting;
      },
      5s))
      << "state " << static_cast<int>(s.state());
  const auto before = s.stats();
  std::this_thread::sleep_for(300ms);  // a few failed attempts against the closed port

  SimServer::Options o;
  o.port = port;
  server = SimServer::start(o, error);
  ASSERT_TRUE(server) << "restart on port " << port << ": " << error;
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= before.snapshots + 10; }, 10s))
      << s.reason();
  EXPECT_EQ(s.state(), ConnectionState::Streaming);
  const auto after = s.stats();
  EXPECT_GE(after.reconnects, 1u);
  EXPECT_EQ(after.connects, 2u);
  EXPECT_EQ(after.decode_errors, 0u);
  // A new session, streaming the new world.
  const auto w = s.welcome();
  ASSERT_TRUE(w);
  EXPECT_NE(w->session_id, first_session);
  const auto view = s.latest_view();
  ASSERT_TRUE(view);
  EXPECT_EQ(throng::test::differs_from_world(*server, *view), "");
}

TEST(NetReconnect, NoReconnectWhenDisabled) {
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  ClientConfig cfg;
  cfg.port = server->port();
  cfg.reconnect = false;
  Session s(io.io(), cfg);
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.state() == ConnectionState::Streaming; }, 10s));
  server.reset();
  ASSERT_TRUE(wait_until([&] { return s.state() == ConnectionState::Stopped; }, 5s));
  EXPECT_FALSE(s.reason().empty());
  EXPECT_EQ(s.stats().reconnects, 0u);
}

TEST(NetReconnect, ARefusalIsFinal) {
  // The other way a connection ends for good: an operator without the secret is refused with
  // a reason, and the client does not retry.
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  ClientConfig cfg;
  cfg.port = server->port();
  cfg.role = throng::protocol::Role::Operator;
  cfg.credentials = "not the secret";
  Session s(io.io(), cfg);
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.state() == ConnectionState::Rejected; }, 10s))
      << "state " << static_cast<int>(s.state());
  EXPECT_FALSE(s.reason().empty());
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(s.state(), ConnectionState::Rejected);
  EXPECT_EQ(s.stats().reconnects, 0u);
}

TEST(NetReconnect, AFullServerMeansTryAgainLater) {
  std::string error;
  SimServer::Options o;
  o.max_clients = 1;
  auto server = SimServer::start(o, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  ClientConfig cfg;
  cfg.port = server->port();
  cfg.reconnect_min_s = 0.1;
  cfg.reconnect_max_s = 0.2;
  auto first = std::make_unique<Session>(io.io(), cfg);
  first->start();
  ASSERT_TRUE(wait_until([&] { return first->state() == ConnectionState::Streaming; }, 10s));
  Session second(io.io(), cfg);
  second.start();
  // Refused as full: it waits and retries instead of giving up.
  ASSERT_TRUE(wait_until([&] { return second.stats().reconnects >= 2; }, 10s));
  EXPECT_NE(second.state(), ConnectionState::Rejected);
  EXPECT_NE(second.reason().find("full"), std::string::npos) << second.reason();
  // Room again once the first one leaves.
  first.reset();
  ASSERT_TRUE(wait_until([&] { return second.state() == ConnectionState::Streaming; }, 10s))
      << second.reason();
}

}  // namespace
