// Fusion, one camera: tracks become Tracked agents, follow their tracks extrapolated to the
// tick time, and only confirmed tracks are born.

#include <gtest/gtest.h>

#include "unit/fusion_support.hpp"

namespace throng::test {
namespace {

TEST(FusionTracks, ConfirmedTrackSpawnsTrackedAgentInItsOwnGroupWithoutPlan) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(7, {4, 5}, {1, 0})}}}});

  ASSERT_EQ(f.people().size(), 1u);
  const auto& p = f.people()[0];
  EXPECT_FALSE(p.ghost);
  EXPECT_EQ(p.cameras, 1u);
  EXPECT_EQ(f.tracked_count(), 1u);
  EXPECT_EQ(f.ghost_count(), 0u);
  ASSERT_TRUE(w.alive(p.agent));
  EXPECT_EQ(w.kinds()[*w.index_of(p.agent)], AgentKind::Tracked);
  const auto g = w.group_of(p.agent);
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(w.group_size(*g), 1u);
  EXPECT_EQ(*w.group_plan(*g), sim::kNoPlan);
  EXPECT_FLOAT_EQ(w.position(p.agent)->x, 4.0f);
  EXPECT_FLOAT_EQ(w.position(p.agent)->y, 5.0f);
  EXPECT_FLOAT_EQ(w.velocity(p.agent)->x, 1.0f);
  EXPECT_TRUE(f.is_person(p.agent));
  EXPECT_FALSE(f.is_ghost(p.agent));

  const auto ev = f.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, PersonEvent::Kind::Appeared);
  EXPECT_EQ(ev[0].person, p.id);
  EXPECT_EQ(ev[0].agent, p.agent);
  EXPECT_TRUE(f.take_events().empty());  // taken once
  EXPECT_EQ(f.stats().appeared, 1u);
}

TEST(FusionTracks, TentativeAndLostTracksAreNotBorn) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam",
                                   1,
                                   0.0,
                                   {track(1, {4, 5}, {}, TrackState::Tentative),
                                    track(2, {8, 5}, {}, TrackState::Lost)}}}});
  EXPECT_TRUE(f.people().empty());
  EXPECT_EQ(w.count(AgentKind::Tracked), 0u);
  // The tentative track confirmed: now it is a person.
  f.update(w, TickTracks{{TrackSet{"cam", 2, 0.0, {track(1, {4, 5})}}}});
  EXPECT_EQ(f.people().size(), 1u);
  EXPECT_EQ(w.count(AgentKind::Tracked), 1u);
}

// Sets every 4 ticks (15 Hz vision at 60 Hz simulation): between sets the agent is the last
// track position moved on by its velocity x age, up to max_extrapolation_s.
TEST(FusionTracks, AgentFollowsTrackExtrapolatedByAge) {
  SceneDesc s = fusion_scene();
  s.fusion.max_extrapolation_s = 0.3f;
  World w = make_world(s);
  Fusion f(s.fusion, s);
  ScriptedCamera cam{"cam", s.sim.dt};
  const Vec2 v{1.2f, -0.4f};
  const auto truth = [&](double t) {
    return Vec2{2.0f + v.x * static_cast<float>(t), 8.0f + v.y * static_cast<float>(t)};
  };
  for (uint64_t tick = 0; tick < 240; ++tick) {
    if (tick % 4 == 0)
      cam.publish(tick, {track(3, truth(static_cast<double>(tick) * s.sim.dt), v)});
    f.update(w, TickTracks{{cam.set(tick)}});
    ASSERT_EQ(f.people().size(), 1u);
    const auto at = w.position(f.people()[0].agent);
    ASSERT_TRUE(at.has_value());
    // Within a set's age of 3 ticks (< 0.3 s) the extrapolation is the truth itself.
    EXPECT_LT(dist(*at, truth(w.time())), 1e-4f) << "tick " << tick;
    w.step();
  }
  EXPECT_EQ(f.stats().appeared, 1u);
  EXPECT_EQ(f.stats().ghosted, 0u);
}

// A set older than max_extrapolation_s (but not yet late) is extrapolated only that far.
TEST(FusionTracks, ExtrapolationStopsAtMaxExtrapolation) {
  SceneDesc s = fusion_scene();
  s.fusion.max_extrapolation_s = 0.3f;
  s.fusion.late_s = 1.0f;
  World w = make_world(s);
  Fusion f(s.fusion, s);
  const Vec2 v{1.0f, 0.0f};
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(3, {5, 5}, v)}}}});
  // The same set, 0.1 s and then 0.6 s old.
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.1, {track(3, {5, 5}, v)}}}});
  EXPECT_NEAR(w.position(f.people()[0].agent)->x, 5.1f, 1e-4f);
  // The track's own extrapolated motion (5.1 -> 5.3) is followed; it then stays at 5.3.
  for (int i = 0; i < 10; ++i) {
    f.update(w, TickTracks{{TrackSet{"cam", 1, 0.6, {track(3, {5, 5}, v)}}}});
  }
  EXPECT_NEAR(w.position(f.people()[0].agent)->x, 5.3f, 1e-4f);
  EXPECT_EQ(f.ghost_count(), 0u);
}

// Tracked agents are not integrated by the simulator: between updates, step() leaves them.
TEST(FusionTracks, WorldStepDoesNotMoveTrackedAgents) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(3, {5, 5}, {1, 0})}}}});
  w.step(10);
  EXPECT_FLOAT_EQ(w.position(f.people()[0].agent)->x, 5.0f);
}

TEST(FusionTracks, TracksOfOneCameraAreSeparatePeopleSortedById) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  // 0.3 m apart: closer than merge_m, but one camera's two tracks are two people.
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(9, {5, 5}), track(4, {5.3f, 5})}}}});
  ASSERT_EQ(f.people().size(), 2u);
  EXPECT_LT(f.people()[0].id, f.people()[1].id);
  // Tracks are taken in id order: track 4 is the first person.
  EXPECT_FLOAT_EQ(f.people()[0].target.x, 5.3f);
  EXPECT_EQ(f.stats().merged, 0u);
}

}  // namespace
}  // namespace throng::test
