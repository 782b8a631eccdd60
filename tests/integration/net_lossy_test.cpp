// A lossy relay (drop 20 %, duplicate 5 %, up to 40 ms extra delay, both directions) between
// one client and the server for ~3 s: the client keeps completing snapshots, every view it
// completes is the server's (ids, positions, attributes exactly; velocities, derived on the
// wire, close: net_loopback_compare.hpp), and within 3 snapshots of the loss stopping it holds
// the current world again.

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "net_loopback_compare.hpp"
#include "net_loopback_harness.hpp"
#include "net_lossy_relay.hpp"
#include "throng/client/session.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using throng::client::ClientConfig;
using throng::client::ConnectionState;
using throng::client::Session;
using throng::test::differs_from_world;
using throng::test::IoThread;
using throng::test::LossyRelay;
using throng::test::SimServer;
using throng::test::wait_until;

TEST(NetLossy, ClientKeepsUpThroughLossAndConvergesRightAfter) {
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  LossyRelay relay(server->port(), {}, 2024);
  relay.set_lossy(false);
  IoThread io;
  ClientConfig cfg;
  cfg.port = server->port();
  cfg.udp_port_override = relay.port();
  cfg.seed = 3;
  Session s(io.io(), cfg);
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 10; }, 10s)) << s.reason();

  // ~3 s of loss. Every view completed meanwhile must be the server's at its tick.
  relay.set_lossy(true);
  const auto before = s.stats();
  const auto loss_end = Clock::now() + 3s;
  uint32_t last_checked = 0;
  size_t checked = 0;
  while (Clock::now() < loss_end) {
    if (const auto v = s.latest_view(); v && v->tick != last_checked) {
      last_checked = v->tick;
      ASSERT_EQ(differs_from_world(*server, *v), "") << "wrong view";
      ++checked;
    }
    std::this_thread::sleep_for(2ms);
  }
  const auto during = s.stats();
  const uint64_t completed = during.snapshots - before.snapshots;
  // 90 snapshots were sent; at 20 % loss most one-part deltas still get through.
  EXPECT_GE(completed, 30u) << "the client stalled under loss";
  EXPECT_GE(checked, 20u);
  EXPECT_GT(during.snapshots_missed, before.snapshots_missed) << "the relay lost nothing?";
  EXPECT_GT(relay.counts().dropped, 0u);
  EXPECT_GT(relay.counts().duplicated, 0u);
  EXPECT_EQ(during.decode_errors, 0u);
  EXPECT_EQ(s.state(), ConnectionState::Streaming);

  // Loss stops. The server's newest tick now is t0; the first complete view of a later tick
  // must come within 3 snapshots, and be the server's.
  relay.set_lossy(false);
  const auto t0 = server->latest_tick();
  ASSERT_TRUE(t0);
  const uint32_t step = server->ticks_per_snapshot();
  throng::protocol::ViewPtr first_after;
  ASSERT_TRUE(wait_until(
      [&] {
        const auto v = s.latest_view();
        if (v && v->tick > *t0) first_after = v;
        return first_after != nullptr;
      },
      3s));
  EXPECT_LE(first_after->tick, *t0 + 3 * step)
      << "converged only " << (first_after->tick - *t0) / step << " snapshots after the loss";
  EXPECT_EQ(differs_from_world(*server, *first_after), "") << "after the loss";
  EXPECT_EQ(s.stats().decode_errors, 0u);
  EXPECT_EQ(s.stats().reconnects, 0u);
}

TEST(NetLossy, HandshakeSurvivesLossToo) {
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  // Heavier loss during the handshake: ConnectRequest and ChallengeResponse are resent.
  LossyRelay relay(server->port(), {0.5, 0.05, 40.0}, 77);
  IoThread io;
  ClientConfig cfg;
  cfg.port = server->port();
  cfg.udp_port_override = relay.port();
  cfg.seed = 4;
  Session s(io.io(), cfg);
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.state() == ConnectionState::Streaming; }, 10s))
      << s.reason();
  relay.set_lossy(false);
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 5; }, 5s));
  EXPECT_EQ(s.stats().decode_errors, 0u);
}

}  // namespace
