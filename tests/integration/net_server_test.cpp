// The server's world side and its snapshot economics: WorldBridge (stable wire ids, headings;
// players and operators are the director's, tests/integration/director_net_test.cpp), the encoding
// cache (one encode per baseline, not per client), interest management and the bandwidth budget.
// Servers on 127.0.0.1, port 0.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "interest.hpp"
#include "net_server_raw_client.hpp"
#include "net_test_world.hpp"
#include "support/scene_builder.hpp"
#include "throng/net/world_bridge.hpp"
#include "throng/sim/world.hpp"

namespace throng::test {
namespace {

using protocol::Role;

// ---- WorldBridge -------------------------------------------------------------------------------

TEST(WorldBridgeTest, DescribesTheScene) {
  const auto scene = walking_scene(10);
  const auto info = net::describe_scene(scene);
  EXPECT_EQ(info.name, "bridge test");
  EXPECT_EQ(info.max_x, 40.0f);
  EXPECT_EQ(info.walls.size(), scene.walls.size());
  ASSERT_EQ(info.zones.size(), 2u);
  EXPECT_EQ(info.zones[1].name, "east");
  const auto q = net::quantization_for(scene);
  EXPECT_TRUE(q.valid());
  EXPECT_EQ(q.tick_rate, 60);
}

TEST(WorldBridgeTest, WireIdsAreStableAndNeverReused) {
  auto world = sim::World::create(walking_scene(300), {2});
  ASSERT_TRUE(world.ok());
  net::WorldBridge bridge(*world);
  std::map<uint64_t, uint32_t> first_seen;  // AgentId → wire id
  std::set<uint32_t> ever;
  for (int round = 0; round < 6; ++round) {
    const auto view = bridge.snapshot();
    ASSERT_EQ(view->agents.size(), world->size());
    EXPECT_TRUE(std::is_sorted(view->agents.begin(), view->agents.end(),
                               [](const auto& a, const auto& b) { return a.id < b.id; }));
    for (size_t i = 0; i < world->size(); ++i) {
      const sim::AgentId id = world->id_at(i);
      const uint32_t wire = bridge.wire_id(id);
      const auto [it, fresh] = first_seen.try_emplace(id.packed(), wire);
      EXPECT_EQ(it->second, wire) << "an agent's wire id changed";
      if (fresh) {
        EXPECT_TRUE(ever.insert(wire).second) << "wire id " << wire << " reused";
      }
    }
    // Steps reorder the arrays (every 16 ticks); despawns and spawns reuse slots.
    for (int k = 0; k < 20; ++k)
      ASSERT_TRUE(world->despawn(world->id_at(k * 7 % world->size())).ok());
    for (int k = 0; k < 20; ++k) {
      sim::AgentSpawn s;
      s.position = {12.0f + static_cast<float>(k), 15.0f};
      s.plan = 0;
      ASSERT_TRUE(world->spawn(s).ok());
    }
    world->step(40);
  }
  // 300 at the start, 20 new ones seen in each of the 5 later rounds.
  EXPECT_EQ(ever.size(), 300u + 5u * 20u);
}

TEST(WorldBridgeTest, StoppedAgentsKeepTheirHeading) {
  sim::SceneDesc scene = walled_scene("still", {{0, 0}, {20, 20}});
  auto world = sim::World::create(scene, {1});
  ASSERT_TRUE(world.ok());
  sim::AgentSpawn s;
  s.position = {5, 5};
  s.velocity = {0, 1.0f};  // walking north, then standing (no plan)
  const auto id = world->spawn(s);
  ASSERT_TRUE(id.ok());
  net::WorldBridge bridge(*world);
  const uint32_t wire = bridge.wire_id(*id);
  const auto walking = bridge.snapshot();
  const uint16_t north = find(*walking, wire)->heading;
  EXPECT_NEAR(north, protocol::kHeadingSteps / 4, 2);
  world->step(300);  // it stops
  const auto stopped = bridge.snapshot();
  const auto* still = find(*stopped, wire);
  ASSERT_TRUE(still);
  ASSERT_EQ(still->vx, 0);
  ASSERT_EQ(still->vy, 0);
  EXPECT_EQ(still->heading, north);
}

// ---- Encoding cache
// ------------------------------------------------------------------------------

// N spectators that acknowledged the same baseline cost one encode per snapshot tick. The
// test drives the frames itself and waits for every ack before the next, so the figure is
// exact rather than statistical.
TEST(EncodeCacheTest, SpectatorsOnTheSameBaselineShareOneEncode) {
  const auto q = test_quantization();
  net::ServerConfig config;
  config.bind_address = "127.0.0.1";
  config.port = 0;
  auto started = net::Server::start(config, test_scene(), q);
  ASSERT_TRUE(started.ok());
  auto& server = **started;
  constexpr size_t kClients = 8;
  std::vector<std::unique_ptr<RawClient>> clients;
  for (size_t i = 0; i < kClients; ++i) {
    clients.push_back(std::make_unique<RawClient>(server.port(), q));
    ASSERT_TRUE(clients.back()->hello(Role::Spectator).welcome);
    ASSERT_TRUE(clients.back()->handshake());
  }
  const auto all_streaming = Clock::now() + 3s;
  while (server.counters().streaming < kClients && Clock::now() < all_streaming) {
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(server.counters().streaming, kClients);

  uint64_t prev_in = server.counters().datagrams_in;
  for (uint32_t frame = 0; frame < 12; ++frame) {
    const uint32_t tick = 2 * (frame + 1);
    const auto before = server.counters();
    server.publish(net::Frame{tick, now_us(), moving_crowd(q, tick, 500)});
    for (auto& c : clients) {
      const uint64_t had = c->snapshots;
      const auto until = Clock::now() + 3s;
      while (c->snapshots == had && Clock::now() < until) c->pump(50ms);  // decodes, acks
      ASSERT_EQ(c->snapshots, had + 1) << "frame " << frame;
      ASSERT_EQ(c->latest->tick, tick);
    }
    // Wait until the server has taken every ack in before the next frame.
    const auto acked = Clock::now() + 3s;
    while (server.counters().datagrams_in < prev_in + kClients && Clock::now() < acked) {
      std::this_thread::sleep_for(1ms);
    }
    const auto after = server.counters();
    prev_in = after.datagrams_in;
    EXPECT_EQ(after.encodes - before.encodes, 1u) << "frame " << frame;
    EXPECT_EQ(after.encode_cache_hits - before.encode_cache_hits, kClients - 1)
        << "frame " << frame;
    EXPECT_EQ(after.full_snapshots - before.full_snapshots, frame == 0 ? kClients : 0u);
  }
  for (const auto& c : clients) EXPECT_EQ(c->decode_failures, 0u);
}

// A client that joins later starts from a full snapshot (exact velocities), so for a while
// its reconstructions differ from the first client's and cost an encode of their own. Once
// the derived velocities have forgotten the difference, the views are equal again, the server
// notices, and both share one encode per frame.
TEST(EncodeCacheTest, ALateJoinerRejoinsTheSharedEncodeOnceViewsConverge) {
  const auto q = test_quantization();
  net::ServerConfig config;
  config.bind_address = "127.0.0.1";
  config.port = 0;
  auto started = net::Server::start(config, test_scene(), q);
  ASSERT_TRUE(started.ok());
  auto& server = **started;
  std::vector<std::unique_ptr<RawClient>> clients;
  const auto join = [&] {
    clients.push_back(std::make_unique<RawClient>(server.port(), q));
    EXPECT_TRUE(clients.back()->hello(Role::Spectator).welcome);
    EXPECT_TRUE(clients.back()->handshake());
    const auto until = Clock::now() + 3s;
    while (server.counters().streaming < clients.size() && Clock::now() < until) {
      std::this_thread::sleep_for(1ms);
    }
    return server.counters().streaming == clients.size();
  };
  ASSERT_TRUE(join());
  std::vector<uint64_t> encodes_per_frame;
  for (uint32_t frame = 0; frame < 80; ++frame) {
    if (frame == 5) {
      ASSERT_TRUE(join());
    }
    const uint32_t tick = 2 * (frame + 1);
    const auto before = server.counters();
    server.publish(net::Frame{tick, now_us(), moving_crowd(q, tick, 300)});
    for (auto& c : clients) {
      const uint64_t had = c->snapshots;
      const auto until = Clock::now() + 3s;
      while (c->snapshots == had && Clock::now() < until) c->pump(50ms);
      ASSERT_EQ(c->snapshots, had + 1) << "frame " << frame;
    }
    const auto acked = Clock::now() + 3s;
    while (server.counters().datagrams_in < before.datagrams_in + clients.size() &&
           Clock::now() < acked) {
      std::this_thread::sleep_for(1ms);
    }
    encodes_per_frame.push_back(server.counters().encodes - before.encodes);
  }
  // Right after the join: two chains, two encodes a frame.
  EXPECT_EQ(encodes_per_frame[7], 2u);
  // At the end: one chain again.
  for (size_t f = 70; f < 80; ++f) EXPECT_EQ(encodes_per_frame[f], 1u) << "frame " << f;
  for (const auto& c : clients) EXPECT_EQ(c->decode_failures, 0u);
}

// ---- Interest and budget
// -------------------------------------------------------------------------

TEST(InterestTest, ViewportAndBudgetPickTheMostRelevant) {
  const auto q = test_quantization();
  const auto frame = moving_crowd(q, 10, 1000);  // agents over [8.5, 91.5] m²
  // The client's leader is agent 999, far outside its viewport.
  net::detail::Interest interest;
  net::detail::InterestRequest r;
  r.frame = frame.get();
  r.viewport = protocol::Viewport{0, 0, 20, 20};
  r.leader = 999;
  r.max_fresh = 100000;
  const auto first = interest.build(q, r);
  // Nothing held yet (no baseline): only agents in view (and the leader) come.
  for (const auto& a : first.view->agents) {
    const bool inside = q.x_of(a) <= 22 && q.y_of(a) <= 22;
    EXPECT_TRUE(inside || a.id == 999) << a.id;
  }
  EXPECT_TRUE(find(*first.view, 999));
  EXPECT_EQ(first.held, 0u);
  EXPECT_GT(first.fresh, 10u);
  EXPECT_LT(first.fresh, 300u);

  // With a baseline, agents outside are held; outside agents come fresh about every 20
  // snapshots (priority 0.05), so over 40 snapshots each comes at least once.
  std::set<uint32_t> outside_fresh;
  protocol::ViewPtr base = first.view;
  for (uint32_t k = 1; k <= 40; ++k) {
    const auto f = moving_crowd(q, 10 + k, 1000);
    r.frame = f.get();
    r.baseline = base.get();
    const auto next = interest.build(q, r);
    for (const auto& a : next.view->agents) {
      const auto* now = find(*f, a.id);
      const auto* held = find(*base, a.id);
      if (a == *now && !(held && *held == a)) {
        if (!(q.x_of(a) <= 22 && q.y_of(a) <= 22)) outside_fresh.insert(a.id);
      }
    }
    base = next.view;
  }
  EXPECT_GT(outside_fresh.size(), 700u);

  // Budget for 10 agents: the leader first, then the inside ones; never more than 10.
  net::detail::Interest tight;
  r.frame = frame.get();
  r.baseline = nullptr;
  r.max_fresh = 10;
  const auto few = tight.build(q, r);
  EXPECT_EQ(few.fresh, 10u);
  EXPECT_TRUE(find(*few.view, 999));
}

struct BudgetRun {
  double bps = 0;  // received, after the first second
  double snapshots_per_s = 0;
  uint64_t per_client_views = 0, encodes = 0, budget_skips = 0, decode_failures = 0;
  size_t held_agents = 0;  // in the client's newest view
};

// One spectator of a 1,500-agent crowd on a budget, measured for two seconds after one of
// warm-up (the initial bucket, half a second of budget, drains meanwhile).
BudgetRun run_on_budget(uint32_t budget_bps) {
  const auto q = test_quantization();
  net::ServerConfig config;
  config.bind_address = "127.0.0.1";
  config.port = 0;
  config.budget_bps = budget_bps;
  auto started = net::Server::start(config, test_scene(), q);
  EXPECT_TRUE(started.ok());
  if (!started.ok()) return {};
  auto& server = **started;
  Publisher publisher(server, q, 1500);
  RawClient c(server.port(), q);
  EXPECT_TRUE(c.hello(Role::Spectator).welcome);
  EXPECT_TRUE(c.handshake());
  const auto warm = Clock::now() + 1s;
  while (Clock::now() < warm) c.pump(10ms);
  const uint64_t bytes0 = c.udp.bytes_received, snaps0 = c.snapshots;
  const auto t0 = Clock::now();
  while (Clock::now() < t0 + 2s) c.pump(10ms);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  BudgetRun r;
  r.bps = static_cast<double>(c.udp.bytes_received - bytes0) * 8.0 / seconds;
  r.snapshots_per_s = static_cast<double>(c.snapshots - snaps0) / seconds;
  const auto counters = server.counters();
  r.per_client_views = counters.per_client_views;
  r.encodes = counters.encodes;
  r.budget_skips = counters.budget_skips;
  r.decode_failures = c.decode_failures;
  r.held_agents = c.latest ? c.latest->agents.size() : 0;
  return r;
}

// What one shared delta snapshot of that crowd costs on the wire, in bits (the budgets below
// are set relative to it, so the tests do not depend on the codec's exact efficiency).
double delta_bits_per_snapshot() {
  // Along a chain of decoded views, as a client holds them (derived velocities).
  const auto q = test_quantization();
  protocol::ViewPtr base =
      protocol::encode_snapshot(q, nullptr, *moving_crowd(q, 100, 1500), 0).view;
  double bits = 0;
  for (uint32_t t = 102; t <= 120; t += 2) {
    const auto e = protocol::encode_snapshot(q, base.get(), *moving_crowd(q, t, 1500), 0);
    bits = static_cast<double>(e.bytes() + e.parts.size() * protocol::kSnapshotHeaderBytes) * 8.0;
    base = e.view;
  }
  return bits;
}

// A token bucket's bound: the rate over the window plus what the bucket holds at most.
double budget_bound(uint32_t budget_bps) {
  return budget_bps + 0.5 * budget_bps / 2.0;
}

TEST(BudgetTest, ALittleOverBudgetSkipsSnapshotsButKeepsTheSharedView) {
  // The shared delta costs about 1.33 snapshots' worth of budget: affordable at 3/4 rate.
  const auto budget = static_cast<uint32_t>(delta_bits_per_snapshot() * 30 * 0.75);
  const BudgetRun r = run_on_budget(budget);
  EXPECT_LE(r.bps, budget_bound(budget)) << "over budget";
  EXPECT_EQ(r.per_client_views, 0u) << "built views of its own instead of waiting";
  EXPECT_GT(r.budget_skips, 0u);
  EXPECT_LT(r.snapshots_per_s, 28.0);
  EXPECT_GT(r.snapshots_per_s, 15.0);
  EXPECT_EQ(r.decode_failures, 0u);
}

TEST(BudgetTest, ShortBudgetSendsPerClientViewsWithinTheBudget) {
  // A third of what the shared delta needs: per-client views, most relevant agents first.
  const auto budget = static_cast<uint32_t>(delta_bits_per_snapshot() * 30 / 3.0);
  const BudgetRun r = run_on_budget(budget);
  EXPECT_LE(r.bps, budget_bound(budget)) << "over budget";
  EXPECT_GT(r.bps, 0.3 * budget) << "far under budget: the estimate is off";
  EXPECT_GT(r.per_client_views, 0u);
  EXPECT_GT(r.snapshots_per_s, 10.0);
  EXPECT_EQ(r.decode_failures, 0u);
  // The client holds much of the crowd, though it could never afford all of it at once.
  EXPECT_GT(r.held_agents, 500u);
}

}  // namespace
}  // namespace throng::test

namespace throng::test {
namespace {

// The real pipeline of throng-server (World → WorldBridge → Server) to a decoding client:
// every snapshot it completes is the view published at that tick (positions exactly).
TEST(PipelineTest, ClientDecodesTheWorldExactly) {
  const auto scene = walking_scene(300);
  auto world = sim::World::create(scene, {1});
  ASSERT_TRUE(world.ok());
  auto server = start_server(scene);
  ASSERT_TRUE(server);
  net::WorldBridge bridge(*world);
  // Connected before the simulation thread starts: no ASSERT may return past a joinable thread.
  RawClient c(server->port(), net::quantization_for(scene));
  ASSERT_TRUE(c.hello(Role::Spectator).welcome);
  ASSERT_TRUE(c.handshake());
  std::mutex mutex;
  std::map<uint32_t, protocol::ViewPtr> published;
  std::atomic<bool> stop{false};
  std::thread sim([&] {
    auto next = Clock::now();
    while (!stop) {
      (void)server->take_commands();  // a spectator sends none that the world takes
      world->step();
      if (bridge.wire_tick() % 2 == 0) {
        auto v = bridge.snapshot();
        {
          const std::lock_guard lock(mutex);
          published[v->tick] = v;
        }
        server->publish(net::Frame{v->tick, now_us(), v});
      }
      next += std::chrono::microseconds(16667);
      std::this_thread::sleep_until(next);
    }
  });
  int matched = 0, wrong = 0;
  uint32_t first_wrong = 0;
  const auto until = Clock::now() + 10s;
  while (matched < 60 && Clock::now() < until) {
    if (!c.pump(100ms)) continue;
    protocol::ViewPtr p;
    {
      const std::lock_guard lock(mutex);
      p = published[c.latest->tick];
    }
    // Pedestrians change velocity quickly (they start, stop, avoid each other): the derived
    // velocities may lag by up to about half a snapshot's change.
    if (!p || !compare_views(*c.latest, *p, 0.5f).empty()) {
      if (wrong++ == 0) first_wrong = c.latest->tick;
    }
    ++matched;
  }
  stop = true;
  sim.join();
  EXPECT_EQ(wrong, 0) << "first at tick " << first_wrong;
  EXPECT_EQ(matched, 60);
  EXPECT_EQ(c.decode_failures, 0u);
}

}  // namespace
}  // namespace throng::test
