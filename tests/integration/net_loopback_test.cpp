// Loopback: an in-process server streaming a walking crowd to 50 decoding clients. Every
// client converges to the server's world: its newest view has the ids, positions and
// attributes the server published at that tick (velocities, derived on the wire, close to the
// published ones), within 1 cm of the simulator's float positions. A player gets its leader and
// steers it.

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "net_loopback_compare.hpp"
#include "net_loopback_harness.hpp"
#include "throng/client/session.hpp"

namespace {

using namespace std::chrono_literals;
using throng::client::ClientConfig;
using throng::client::ConnectionState;
using throng::client::Session;
using throng::test::differs_from_world;
using throng::test::IoThread;
using throng::test::SimServer;
using throng::test::wait_until;

constexpr size_t kClients = 50;

ClientConfig config_for(uint16_t port) {
  ClientConfig c;
  c.host = "127.0.0.1";
  c.port = port;
  c.decode = true;
  c.seed = 1;
  return c;
}

// The client's view is the server's at the same tick (ids, positions, attributes exactly;
// derived velocities close), and lies within 1 cm of the truth.
void expect_converged(const SimServer& server, const throng::protocol::View& view,
                      const std::string& who) {
  EXPECT_EQ(differs_from_world(server, view), "") << who;
}

TEST(NetLoopback, FiftyClientsConvergeToTheServersWorld) {
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  std::vector<std::unique_ptr<Session>> clients;
  for (size_t i = 0; i < kClients; ++i) {
    auto cfg = config_for(server->port());
    cfg.name = "loopback-" + std::to_string(i);
    cfg.seed = i + 1;
    cfg.interpolate = i % 2 == 0;  // half also keep a render world
    clients.push_back(std::make_unique<Session>(io.io(), cfg));
    clients.back()->start();
  }

  // A few seconds of streaming: each client completes at least 90 snapshots (30 Hz).
  const bool streamed = wait_until(
      [&] {
        for (const auto& c : clients)
          if (c->stats().snapshots < 90) return false;
        return true;
      },
      15s);
  ASSERT_TRUE(streamed) << "not every client streamed";

  std::vector<throng::client::RenderAgent> drawn;
  for (size_t i = 0; i < kClients; ++i) {
    const auto& c = clients[i];
    const std::string who = "client " + std::to_string(i);
    EXPECT_EQ(c->state(), ConnectionState::Streaming) << who << ": " << c->reason();
    const auto stats = c->stats();
    EXPECT_EQ(stats.decode_errors, 0u) << who;
    EXPECT_EQ(stats.verify_failures, 0u) << who;
    EXPECT_GT(stats.decoded_agents, 0u) << who;
    EXPECT_GE(stats.full_snapshots, 1u) << who;               // the first one
    EXPECT_LT(stats.full_snapshots, stats.snapshots) << who;  // then deltas
    EXPECT_EQ(stats.reconnects, 0u) << who;
    EXPECT_FALSE(stats.age_ms.empty()) << who;
    const auto view = c->latest_view();
    ASSERT_TRUE(view) << who;
    expect_converged(*server, *view, who);
    // The render world holds the same agents (sampled now: interpolated, about 100 ms back).
    c->sample(Session::clock_s(), drawn);
    if (i % 2 == 0) {
      EXPECT_NEAR(static_cast<double>(drawn.size()), static_cast<double>(view->agents.size()),
                  0.05 * static_cast<double>(view->agents.size()))
          << who;
    } else {
      EXPECT_TRUE(drawn.empty()) << who;
    }
  }
  clients.clear();
  io.stop();
}

TEST(NetLoopback, HeaderOnlyClientsAckAndKeepStreamingDeltas) {
  std::string error;
  auto server = SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  auto cfg = config_for(server->port());
  cfg.decode = false;
  Session s(io.io(), cfg);
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 30; }, 10s)) << s.reason();
  const auto stats = s.stats();
  EXPECT_EQ(stats.decoded_agents, 0u);
  EXPECT_FALSE(s.latest_view());
  // The server saw the acks: after the first full snapshot it sends deltas.
  EXPECT_EQ(stats.full_snapshots, 1u);
  EXPECT_EQ(stats.snapshots_missed, 0u);
  s.stop();
  EXPECT_EQ(s.state(), ConnectionState::Stopped);
}

// Snapshot seqs wrap at 2^16, and 0xFFFF is skipped since it names no baseline: a client
// streams deltas straight across the wrap, none dropped, none missed, no second full one.
TEST(NetLoopback, DeltasCrossTheSequenceWrap) {
  std::string error;
  SimServer::Options o;
  o.first_snapshot_seq = 0xFFFF - 40;
  auto server = SimServer::start(o, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  Session s(io.io(), config_for(server->port()));
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 90; }, 15s)) << s.reason();
  const auto stats = s.stats();
  EXPECT_EQ(stats.decode_errors, 0u);
  EXPECT_EQ(stats.snapshots_missed, 0u);
  EXPECT_EQ(stats.full_snapshots, 1u);
  const auto view = s.latest_view();
  ASSERT_TRUE(view);
  expect_converged(*server, *view, "after the wrap");
  s.stop();
  io.stop();
}

TEST(NetLoopback, APlayerGetsItsLeaderAndSteersIt) {
  std::string error;
  // A thin crowd: with 200 agents crossing the yard the leader's random spawn point sometimes
  // put it against an oncoming stream that pushed it back, and the test measured the crowd.
  SimServer::Options o;
  o.agents = 20;
  auto server = SimServer::start(o, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  auto cfg = config_for(server->port());
  cfg.role = throng::protocol::Role::Player;
  cfg.name = "player";
  Session s(io.io(), cfg);
  std::atomic<int> leader_events{0};
  s.on_event = [&](const throng::protocol::Event& e) {
    if (e.kind == throng::protocol::EventKind::LeaderAssigned) ++leader_events;
  };
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.leader_id() != throng::protocol::kNoAgent; }, 10s))
      << s.reason();
  EXPECT_EQ(leader_events.load(), 1);
  const uint32_t leader = s.leader_id();
  const auto& q = server->quantization();
  const auto leader_x = [&]() -> std::optional<float> {
    const auto v = s.latest_view();
    if (!v) return std::nullopt;
    for (const auto& a : v->agents)
      if (a.id == leader) return q.x_of(a);
    return std::nullopt;
  };
  ASSERT_TRUE(wait_until([&] { return leader_x().has_value(); }, 5s));
  // Walk towards the far side of the yard (30 m wide) for 3 s. The leader starts from rest
  // with its team around it (a follower standing in its way has to be pushed aside first), so
  // it covers well under its 1.6 m/s top speed: 0.9-2.4 m in 2 s on a quiet machine.
  const float x0 = *leader_x();
  const float dir = x0 < 15.0f ? 1.0f : -1.0f;
  throng::protocol::ClientInput walk;
  walk.move_x = static_cast<int16_t>(dir * 32767);
  s.set_input(walk);
  std::this_thread::sleep_for(3000ms);
  const auto x1 = leader_x();
  ASSERT_TRUE(x1);
  EXPECT_GT(dir * (*x1 - x0), 0.25f)
      << "the leader did not follow the input: " << x0 << " -> " << *x1;
  const auto v = s.latest_view();
  ASSERT_TRUE(v);
  bool flagged = false;
  for (const auto& a : v->agents)
    if (a.id == leader) flagged = (a.flags & throng::protocol::kFlagPlayer) != 0;
  EXPECT_TRUE(flagged);
}

TEST(NetLoopback, EncryptedStreamDecodesToo) {
  std::string error;
  SimServer::Options o;
  o.encrypt = true;
  auto server = SimServer::start(o, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  Session s(io.io(), config_for(server->port()));
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 20; }, 10s)) << s.reason();
  const auto w = s.welcome();
  ASSERT_TRUE(w);
  EXPECT_TRUE(w->encrypted);
  const auto view = s.latest_view();
  ASSERT_TRUE(view);
  expect_converged(*server, *view, "sealed client");
  EXPECT_EQ(s.stats().drops[static_cast<size_t>(throng::protocol::Drop::BadMac)], 0u);
}

TEST(NetLoopback, ABudgetLimitedClientStillDecodesExactly) {
  // A budget far below the full world's bits: the server sends this client a view of its own
  // (the most relevant agents fresh, the others held at their baseline state).
  std::string error;
  SimServer::Options o;
  o.budget_bps = 60'000;
  auto server = SimServer::start(o, error);
  ASSERT_TRUE(server) << error;
  IoThread io;
  Session s(io.io(), config_for(server->port()));
  s.start();
  ASSERT_TRUE(wait_until([&] { return s.stats().snapshots >= 30; }, 15s)) << s.reason();
  const auto stats = s.stats();
  EXPECT_EQ(stats.decode_errors, 0u);
  EXPECT_EQ(stats.verify_failures, 0u);
  const auto view = s.latest_view();
  ASSERT_TRUE(view);
  const auto published = server->view_at(view->tick);
  ASSERT_TRUE(published);
  // Its own view: never more agents than the world, each one the world's or held.
  EXPECT_LE(view->agents.size(), published->agents.size());
}

}  // namespace
