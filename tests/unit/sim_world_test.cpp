// World API: ids, spawning, external agents, validation, determinism, the thread pool.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

#include "support/scene_builder.hpp"
#include "thread_pool.hpp"
#include "throng/sim/world.hpp"

using namespace throng::sim;
using throng::test::add_box_walls;
using throng::test::make_plan;
using throng::test::make_spawner;
using throng::test::walled_scene;

namespace {

// A 30 x 20 m room with a pillar, two goals and one wandering spawner.
SceneDesc small_scene(uint32_t agents = 300) {
  SceneDesc s = walled_scene("room", {{0, 0}, {30, 20}});
  add_box_walls(s, {14, 8}, {16, 12});  // the pillar
  s.goals.push_back({"west", Area::make_rect({1, 1}, {5, 19}), {}});
  s.goals.push_back({"east", Area::make_rect({25, 1}, {29, 19}), {}});
  s.plans = {make_plan("wander", {0, 1})};
  s.spawners = {make_spawner("all", Area::make_rect({1, 1}, {29, 7}), agents,
                             {{1, 2, 3}, {0.5f, 0.3f, 0.2f}})};
  return s;
}

World make(const SceneDesc& s, unsigned threads = 1) {
  auto w = World::create(s, WorldOptions{threads});
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  return std::move(*w);
}

}  // namespace

TEST(World, CreatesTheSpawnersInitialAgents) {
  World w = make(small_scene(300));
  EXPECT_EQ(w.size(), 300u);
  EXPECT_EQ(w.count(AgentKind::Virtual), 300u);
  EXPECT_LT(w.group_count(), 300u);  // some groups of 2 and 3
  EXPECT_EQ(w.stats().static_builds, 1u);
}

TEST(World, RejectsUnsimulatableScenes) {
  SceneDesc s = small_scene();
  s.bounds = {{0, 0}, {0, 10}};
  auto w = World::create(s);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, ErrorCode::InvalidScene);

  s = small_scene();
  s.sim.dt = 0.0;
  EXPECT_FALSE(World::create(s).ok());

  s = small_scene();
  s.plans[0].goals = {7};
  auto bad_goal = World::create(s);
  ASSERT_FALSE(bad_goal.ok());
  EXPECT_NE(bad_goal.error().message.find("wander"), std::string::npos);
}

TEST(World, SpawnAndDespawnKeepOtherIdsAndNeverReuseOne) {
  World w = make(small_scene(200));
  w.step(30);
  std::vector<AgentId> ids;
  for (size_t i = 0; i < w.size(); ++i) ids.push_back(w.id_at(i));
  // Remove every third agent, add 50 new ones, and step through a reorder.
  std::vector<AgentId> removed, kept;
  for (size_t k = 0; k < ids.size(); ++k) (k % 3 == 0 ? removed : kept).push_back(ids[k]);
  std::vector<Vec2> kept_pos;
  for (AgentId id : kept) kept_pos.push_back(*w.position(id));
  for (AgentId id : removed) ASSERT_TRUE(w.despawn(id).ok());
  for (size_t k = 0; k < kept.size(); ++k) {  // same agent, same place, whatever its index
    const auto p = w.position(kept[k]);
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->x, kept_pos[k].x);
    EXPECT_EQ(p->y, kept_pos[k].y);
  }
  std::set<uint64_t> all;
  for (AgentId id : ids) all.insert(id.packed());
  for (int k = 0; k < 50; ++k) {
    AgentSpawn s;
    s.position = {10.0f + 0.7f * static_cast<float>(k % 10),
                  15.0f + 0.7f * static_cast<float>(k / 10)};
    s.plan = 0;
    auto id = w.spawn(s);
    ASSERT_TRUE(id.ok());
    EXPECT_TRUE(all.insert(id->packed()).second) << "an id was handed out twice";
  }
  for (AgentId id : removed) {
    EXPECT_FALSE(w.alive(id));
    EXPECT_EQ(w.despawn(id).code, ErrorCode::NotFound);
  }
  w.step(40);  // crosses reorder ticks
  for (AgentId id : kept) EXPECT_TRUE(w.alive(id));
  EXPECT_EQ(w.size(), kept.size() + 50);
  EXPECT_GE(w.stats().reorders, 2u);
  EXPECT_EQ(w.stats().static_builds, 1u);  // no rebuild of walls, fields or grid
}

TEST(World, ExternalAgentsAreNotIntegratedAndBadInputIsRefused) {
  World w = make(small_scene(100));
  AgentSpawn s;
  s.position = {10, 15};
  s.kind = AgentKind::Tracked;
  const AgentId id = *w.spawn(s);
  ASSERT_TRUE(w.set_external_state(id, {11, 15}, {1, 0}).ok());
  w.step();
  EXPECT_EQ(w.position(id)->x, 11.0f);  // set from outside, never moved by forces
  EXPECT_EQ(w.velocity(id)->x, 1.0f);

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(w.set_external_state(id, {nan, 15}, {0, 0}).code, ErrorCode::InvalidArgument);
  EXPECT_EQ(w.set_external_state(id, {11, 15}, {inf, 0}).code, ErrorCode::InvalidArgument);
  EXPECT_EQ(w.set_external_state(id, {-50, 15}, {0, 0}).code, ErrorCode::OutOfBounds);
  EXPECT_EQ(w.set_external_state(id, {11, 15}, {40, 0}).code, ErrorCode::InvalidArgument);
  EXPECT_EQ(w.set_external_state(w.id_at(0), {11, 15}, {0, 0}).code, ErrorCode::InvalidArgument);
  EXPECT_EQ(w.stats().rejected_inputs, 5u);
  EXPECT_EQ(w.position(id)->x, 11.0f);  // nothing of it entered the world
  EXPECT_EQ(w.spawn(AgentSpawn{{nan, 1}}).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(w.spawn(AgentSpawn{{100, 1}}).error().code, ErrorCode::OutOfBounds);
  w.step(10);
  for (size_t i = 0; i < w.size(); ++i) ASSERT_TRUE(std::isfinite(w.pos_x()[i]));
}

TEST(World, FollowersGoWhereTheirLeaderGoes) {
  SceneDesc s = small_scene(0);
  World w = make(s);
  AgentSpawn ls;
  ls.position = {5, 10};
  ls.kind = AgentKind::Remote;
  const AgentId leader = *w.spawn(ls);
  const GroupId team = *w.create_group(kNoPlan);
  ASSERT_TRUE(w.set_group_leader(team, leader).ok());
  for (int k = 0; k < 3; ++k) {
    AgentSpawn f;
    f.position = {4.0f, 9.0f + static_cast<float>(k)};
    f.group = team;
    ASSERT_TRUE(w.spawn(f).ok());
  }
  EXPECT_EQ(w.group_size(team), 4u);
  // The leader walks east at 1 m/s for 10 s (above the pillar).
  Vec2 p{5, 16};
  for (int t = 0; t < 600; ++t) {
    p.x += 1.0f / 60.0f;
    ASSERT_TRUE(w.set_external_state(leader, p, {1, 0}).ok());
    w.step();
  }
  for (size_t i = 0; i < w.size(); ++i) {
    if (w.kinds()[i] != AgentKind::Virtual) continue;
    const float d = std::hypot(w.pos_x()[i] - p.x, w.pos_y()[i] - p.y);
    EXPECT_LT(d, 3.0f) << "a follower was left behind";
  }
}

TEST(World, SameSeedSameWorldForOneAndTwoThreads) {
  const SceneDesc s = small_scene(400);
  World a = make(s, 1), b = make(s, 2), c = make(s, 1);
  for (int t = 0; t < 300; ++t) {
    a.step();
    b.step();
    c.step();
  }
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_EQ(a.state_hash(), c.state_hash());
  SceneDesc other = s;
  other.sim.seed = 2;
  World d = make(other, 2);
  d.step(300);
  EXPECT_NE(a.state_hash(), d.state_hash());  // the hash does see the state
}

TEST(ThreadPool, RunsEveryTaskOnceAndIsReusable) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.size(), 3u);
  for (int round = 0; round < 200; ++round) {
    std::vector<std::atomic<int>> hits(97);
    pool.run(hits.size(), [&](size_t t) { hits[t].fetch_add(1); });
    for (auto& h : hits) ASSERT_EQ(h.load(), 1);
  }
  std::vector<int> seen(10000, 0);
  pool.parallel_for(
      seen.size(),
      [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) seen[i]++;
      },
      64);
  for (int v : seen) ASSERT_EQ(v, 1);
}

TEST(World, RefusesWhatWouldBreakTheArithmetic) {
  World w = make(small_scene(10));
  EXPECT_FALSE(w.id_at(w.size()).valid());
  EXPECT_FALSE(w.id_at(1u << 30).valid());
  AgentSpawn fast;
  fast.position = {10, 15};
  fast.velocity = {1e20f, 0};
  fast.kind = AgentKind::Tracked;
  EXPECT_EQ(w.spawn(fast).error().code, ErrorCode::InvalidArgument);
  AgentSpawn big;
  big.position = {10, 15};
  big.radius = 1.5f;  // > cutoff / 2
  EXPECT_EQ(w.spawn(big).error().code, ErrorCode::InvalidArgument);

  ForceParams p = w.force_params();
  p.B = 0.0f;
  EXPECT_FALSE(w.set_force_params(p).ok());
  p = w.force_params();
  p.cutoff = 1.0f;
  EXPECT_FALSE(w.set_force_params(p).ok());
  p = w.force_params();
  p.sliding_fix = false;
  EXPECT_TRUE(w.set_force_params(p).ok());
  EXPECT_FALSE(w.force_params().sliding_fix);

  SceneDesc s = small_scene(10);
  s.crowd.speed_min = 2.0f;
  s.crowd.speed_max = 1.0f;
  EXPECT_EQ(World::create(s).error().code, ErrorCode::InvalidScene);
  s = small_scene(10);
  s.plans[0].dwell_min = -1.0f;
  EXPECT_EQ(World::create(s).error().code, ErrorCode::InvalidScene);
  s = small_scene(10);
  s.spawners[0].rate = 1e30f;
  EXPECT_EQ(World::create(s).error().code, ErrorCode::InvalidScene);
  s = small_scene(10);
  s.field_resolution = 0.0f;
  EXPECT_EQ(World::create(s).error().code, ErrorCode::InvalidScene);
}

TEST(World, DeepOverlapSeparatesWithoutNaN) {
  SceneDesc s = small_scene(0);
  s.sim.force.B = 0.005f;  // steep: e^(overlap/B) would overflow a float without the caps
  World w = make(s);
  AgentSpawn a;
  a.position = {10, 15};
  a.radius = 0.35f;
  const AgentId ia = *w.spawn(a);
  a.position = {10.05f, 15};
  const AgentId ib = *w.spawn(a);
  w.step(120);
  const Vec2 pa = *w.position(ia), pb = *w.position(ib);
  ASSERT_TRUE(is_finite(pa) && is_finite(pb));
  EXPECT_GT(std::hypot(pa.x - pb.x, pa.y - pb.y), 0.5f);  // pushed apart, not frozen
}

TEST(World, AVirtualLeaderStillFollowsThePlan) {
  SceneDesc s = small_scene(0);
  s.plans[0].end = PlanEnd::Sink;
  s.plans[0].goals = {1};  // east
  World w = make(s);
  const GroupId g = *w.create_group(0);
  AgentSpawn a;
  a.position = {20, 15};
  a.group = g;
  const AgentId leader = *w.spawn(a);
  ASSERT_TRUE(w.set_group_leader(g, leader).ok());
  a.position = {19, 15};
  ASSERT_TRUE(w.spawn(a).ok());
  w.step(1200);
  EXPECT_GE(w.stats().arrived, 1u) << "the group never reached its sink";
}

TEST(ThreadPool, RethrowsATasksExceptionAfterAllTasksFinish) {
  ThreadPool pool(2);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.run(64,
                        [&](size_t t) {
                          ran.fetch_add(1);
                          if (t == 7) throw std::runtime_error("task 7");
                        }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 64);
  std::atomic<int> again{0};
  pool.run(10, [&](size_t) { again.fetch_add(1); });  // still usable
  EXPECT_EQ(again.load(), 10);
}

// Large enough that the grid's counting sort runs in several chunks and its scan in several
// blocks (>= 2,048 agents per chunk, >= 4,096 cells per block): the parallel paths must give
// the same world as the serial one.
TEST(World, MultiChunkGridGivesTheSameWorldAsOneThread) {
  SceneDesc s;
  s.name = "field";
  s.bounds = {{0, 0}, {200, 200}};  // 10,000 grid cells of 2 m
  s.goals = {{"w", Area::make_rect({1, 1}, {20, 199}), {}},
             {"e", Area::make_rect({180, 1}, {199, 199}), {}}};
  s.plans = {make_plan("cross", {0, 1})};
  s.spawners = {make_spawner("all", Area::make_rect({1, 1}, {199, 199}), 8000,
                             {{1, 2, 3}, {0.5f, 0.3f, 0.2f}})};
  World one = make(s, 1), four = make(s, 4);
  for (int t = 0; t < 100; ++t) {
    one.step();
    four.step();
  }
  EXPECT_EQ(one.state_hash(), four.state_hash());
  EXPECT_EQ(four.thread_count(), 4u);
}

TEST(World, FollowersDoNotHoldBackTheirVirtualLeader) {
  // A player's leader is a virtual agent steered to a point target; its team trails it. Group
  // gaze and attraction on the leader itself would make the team a brake.
  SceneDesc s = small_scene(0);
  World w = make(s);
  const GroupId g = *w.create_group(kNoPlan);
  AgentSpawn a;
  a.position = {3, 17};
  a.desired_speed = 1.5f;
  a.group = g;
  const AgentId leader = *w.spawn(a);
  ASSERT_TRUE(w.set_group_leader(g, leader).ok());
  for (int k = 0; k < 3; ++k) {
    AgentSpawn f;
    f.position = {2.0f, 16.0f + static_cast<float>(k)};
    f.group = g;
    ASSERT_TRUE(w.spawn(f).ok());
  }
  ASSERT_TRUE(w.set_group_target(g, {28, 17}).ok());
  w.step(120);  // 2 s to get going
  const Vec2 before = *w.position(leader);
  w.step(240);  // 4 s of walking east above the pillar
  const Vec2 after = *w.position(leader);
  const float speed = (after.x - before.x) / 4.0f;
  EXPECT_GT(speed, 1.2f) << "the leader walked at " << speed << " m/s, desired 1.5";
}
