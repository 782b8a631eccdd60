// Ghosts: a person whose data is late or whose track is lost walks on as a Virtual agent by
// the social-force model, comes back to its track without a jump, or times out.

#include <gtest/gtest.h>

#include "unit/fusion_support.hpp"

namespace throng::test {
namespace {

constexpr float kMaxJump = 0.5f;  // m per tick: the continuity requirement

struct GhostRun {
  SceneDesc scene = fusion_scene();
  World world;
  Fusion fusion;
  ScriptedCamera cam;
  float worst_step = 0.0f;  // largest per-tick displacement of the person's agent
  explicit GhostRun(SceneDesc s)
      : scene(std::move(s)),
        world(make_world(scene)),
        fusion(scene.fusion, scene),
        cam{"cam", scene.sim.dt} {}

  // One tick: update with the camera's newest set, measure the agent's move, step.
  void tick(AgentId watched = {}) {
    const uint64_t t = world.tick();
    const auto before = watched.valid() ? world.position(watched) : std::nullopt;
    fusion.update(world, TickTracks{{cam.set(t)}});
    if (before) {
      const auto after = world.position(watched);
      if (after) worst_step = std::max(worst_step, dist(*before, *after));
    }
    world.step();
  }
};

// The person walks east at 1.2 m/s. The camera stalls for 1.5 s (its set ages past late_s),
// the agent walks on as a ghost; the person meanwhile slowed to 0.6 m/s, so on return the
// track is ~0.6 m behind the ghost. The agent slides back onto it.
void late_then_return(uint32_t returning_id) {
  GhostRun r(fusion_scene());
  const double dt = r.scene.sim.dt;
  const Vec2 v1{1.2f, 0.0f}, v2{0.6f, 0.0f};
  const double stall_from = 1.0, stall_to = 2.5;
  const auto truth = [&](double t) {
    if (t <= stall_from) return Vec2{3.0f + v1.x * static_cast<float>(t), 6.0f};
    return Vec2{
        3.0f + v1.x * static_cast<float>(stall_from) + v2.x * static_cast<float>(t - stall_from),
        6.0f};
  };
  const auto vel = [&](double t) { return t <= stall_from ? v1 : v2; };

  AgentId agent;
  uint32_t person = 0;
  bool ghosted = false;
  for (uint64_t tick = 0; tick < 6 * 60; ++tick) {
    const double t = static_cast<double>(tick) * dt;
    const bool stalled = t > stall_from && t < stall_to;
    if (!stalled && tick % 2 == 0) {
      r.cam.publish(tick, {track(t < stall_to ? 11 : returning_id, truth(t), vel(t))});
    }
    r.tick(agent);
    ASSERT_EQ(r.fusion.people().size(), 1u) << "t " << t;
    const auto& p = r.fusion.people()[0];
    if (tick == 0) {
      agent = p.agent;
      person = p.id;
    }
    EXPECT_EQ(p.id, person);
    EXPECT_EQ(p.agent, agent);
    if (p.ghost) {
      ghosted = true;
      EXPECT_EQ(r.world.kinds()[*r.world.index_of(agent)], AgentKind::Virtual);
      EXPECT_TRUE(r.fusion.is_ghost(agent));
      EXPECT_NEAR(*r.world.desired_speed(agent), 1.2f, 1e-5f);
      EXPECT_GT(t, stall_from + r.scene.fusion.late_s - 2 * dt);
      EXPECT_LT(t, stall_to + 2 * dt);
    }
  }
  EXPECT_TRUE(ghosted);
  const auto ev = r.fusion.take_events();
  EXPECT_EQ(count_events(ev, PersonEvent::Kind::Ghosted), 1u);
  EXPECT_EQ(count_events(ev, PersonEvent::Kind::Returned), 1u);
  EXPECT_EQ(count_events(ev, PersonEvent::Kind::Removed), 0u);
  EXPECT_LE(r.worst_step, kMaxJump);
  // Ends on the track (the last set's extrapolation), tracked again.
  const double t_end = r.world.time();
  EXPECT_LT(dist(*r.world.position(agent), truth(t_end - dt)), 1e-3f);
  EXPECT_EQ(r.world.kinds()[*r.world.index_of(agent)], AgentKind::Tracked);
  EXPECT_FALSE(r.fusion.is_ghost(agent));
}

TEST(FusionGhost, LateDataGhostWalksOnAndReturnsToSameIdWithoutJump) {
  late_then_return(11);
}

TEST(FusionGhost, GhostReassociatedByPositionToNewTrackIdWithoutJump) {
  late_then_return(42);
}

TEST(FusionGhost, GhostWalksStraightAheadAtTrackSpeed) {
  GhostRun r(fusion_scene());
  r.cam.publish(0, {track(1, {3, 4}, {1.0f, 0.5f})});
  for (int i = 0; i < 120; ++i) r.tick();  // the set ages: ghost after late_s
  const auto& p = r.fusion.people()[0];
  ASSERT_TRUE(p.ghost);
  const Vec2 at = *r.world.position(p.agent);
  // Walked on along (1, 0.5) from where it was extrapolated to (3.3, 4.15).
  EXPECT_GT(at.x, 4.0f);
  EXPECT_NEAR((at.y - 4.15f) / (at.x - 3.3f), 0.5f, 0.05f);
  EXPECT_NEAR(length(*r.world.velocity(p.agent)), length(Vec2{1.0f, 0.5f}), 0.15f);
}

TEST(FusionGhost, StoppedPersonsGhostStands) {
  GhostRun r(fusion_scene());
  r.cam.publish(0, {track(1, {6, 6})});
  for (int i = 0; i < 180; ++i) r.tick();
  const auto& p = r.fusion.people()[0];
  ASSERT_TRUE(p.ghost);
  EXPECT_LT(dist(*r.world.position(p.agent), {6, 6}), 0.05f);
  EXPECT_FLOAT_EQ(*r.world.desired_speed(p.agent), 0.0f);
}

TEST(FusionGhost, GhostMinSpeedIsAFloorOnTheWalkingSpeed) {
  SceneDesc s = fusion_scene();
  s.fusion.ghost_min_speed = 0.8f;
  GhostRun r(s);
  r.cam.publish(0, {track(1, {6, 6}, {0.3f, 0})});
  for (int i = 0; i < 60; ++i) r.tick();
  ASSERT_TRUE(r.fusion.people()[0].ghost);
  EXPECT_FLOAT_EQ(*r.world.desired_speed(r.fusion.people()[0].agent), 0.8f);
}

// A ghost is an ordinary social-force agent: it walks round someone standing in its way.
TEST(FusionGhost, GhostEvadesAStandingAgent) {
  GhostRun r(fusion_scene());
  sim::AgentSpawn obstacle;
  obstacle.position = {8.0f, 6.2f};
  obstacle.radius = 0.3f;
  ASSERT_TRUE(r.world.spawn(obstacle).ok());  // no plan: stands
  r.cam.publish(0, {track(1, {4, 6}, {1.2f, 0})});
  float closest = 1e9f;
  for (int i = 0; i < 7 * 60; ++i) {
    r.tick();
    const auto& p = r.fusion.people()[0];
    if (!p.ghost) continue;
    closest = std::min(closest, dist(*r.world.position(p.agent), obstacle.position));
  }
  const auto& p = r.fusion.people()[0];
  ASSERT_TRUE(p.ghost);
  EXPECT_GT(r.world.position(p.agent)->x, 10.0f);  // got past it
  // Walking straight on it would pass 0.2 m from its centre; the social force keeps it off
  // (about 0.46 m: bodies of 0.3 + 0.3 m overlap a little, as in any dense crowd).
  EXPECT_GT(closest, 0.35f);
}

// Walking at a wall, the ghost is held by the wall force and its bounded target: it stays in.
TEST(FusionGhost, GhostStopsAtTheWall) {
  GhostRun r(fusion_scene());
  r.cam.publish(0, {track(1, {17, 6}, {1.5f, 0})});
  for (int i = 0; i < 5 * 60; ++i) r.tick();
  const auto& p = r.fusion.people()[0];
  ASSERT_TRUE(p.ghost);
  const Vec2 at = *r.world.position(p.agent);
  EXPECT_LT(at.x, 20.0f - 0.2f);
  EXPECT_GT(at.x, 18.5f);
}

TEST(FusionGhost, LostTrackGhostsAtOnceAndReturnsWhenConfirmedAgain) {
  GhostRun r(fusion_scene());
  r.cam.publish(0, {track(5, {6, 6}, {1, 0})});
  r.tick();
  r.cam.publish(1, {track(5, {6, 6}, {1, 0}, TrackState::Lost)});
  r.tick();
  EXPECT_EQ(r.fusion.ghost_count(), 1u);
  for (int i = 0; i < 30; ++i) r.tick();
  const Vec2 at = *r.world.position(r.fusion.people()[0].agent);
  r.cam.publish(r.world.tick(), {track(5, at + Vec2{0.3f, 0}, {1, 0})});
  r.tick();
  EXPECT_EQ(r.fusion.ghost_count(), 0u);
  EXPECT_EQ(r.fusion.people().size(), 1u);
  EXPECT_EQ(r.fusion.stats().returned, 1u);
  EXPECT_EQ(r.fusion.stats().appeared, 1u);
}

TEST(FusionGhost, GhostNotReassociatedWithinTimeoutIsRemoved) {
  SceneDesc s = fusion_scene();
  s.fusion.ghost_timeout_s = 2.0f;
  GhostRun r(s);
  r.cam.publish(0, {track(1, {5, 6}, {0.5f, 0})});
  r.tick();
  const AgentId agent = r.fusion.people()[0].agent;
  double ghosted_at = -1, removed_at = -1;
  for (int i = 0; i < 4 * 60; ++i) {
    const double t = r.world.time();
    r.tick();
    for (const PersonEvent& e : r.fusion.take_events()) {
      if (e.kind == PersonEvent::Kind::Ghosted) ghosted_at = t;
      if (e.kind == PersonEvent::Kind::Removed) {
        removed_at = t;
        EXPECT_EQ(e.agent, agent);
      }
    }
  }
  ASSERT_GE(ghosted_at, 0.0);
  ASSERT_GE(removed_at, 0.0);
  EXPECT_NEAR(removed_at - ghosted_at, 2.0, 2 * s.sim.dt);
  EXPECT_FALSE(r.world.alive(agent));
  EXPECT_TRUE(r.fusion.people().empty());
  EXPECT_EQ(r.fusion.stats().removed, 1u);
  // The track far away afterwards is a new person.
  r.cam.publish(r.world.tick(), {track(1, {15, 6})});
  r.tick();
  ASSERT_EQ(r.fusion.people().size(), 1u);
  EXPECT_EQ(r.fusion.people()[0].id, 2u);
}

// A new track beyond the grown gate is someone else: the ghost stays a ghost.
TEST(FusionGhost, TrackBeyondTheGateIsANewPerson) {
  GhostRun r(fusion_scene());
  r.cam.publish(0, {track(1, {5, 6})});
  for (int i = 0; i < 60; ++i) r.tick();  // ghost at ~0.5 s; gate 1.2 + 0.5 x 0.5 s
  ASSERT_EQ(r.fusion.ghost_count(), 1u);
  r.cam.publish(r.world.tick(), {track(2, {5, 8})});  // 2 m away
  r.tick();
  EXPECT_EQ(r.fusion.people().size(), 2u);
  EXPECT_EQ(r.fusion.ghost_count(), 1u);
  EXPECT_EQ(r.fusion.stats().reassociated, 0u);
}

}  // namespace
}  // namespace throng::test
