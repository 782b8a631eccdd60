// Cameras: one that fails turns its people into ghosts and gets them back by position when it
// recovers; two that overlap see one person, merged, and hand it over when one loses it.

#include <gtest/gtest.h>

#include <map>

#include "unit/fusion_support.hpp"

namespace throng::test {
namespace {

constexpr float kMaxJump = 0.5f;

// Three people walking east in lanes 2.5 m apart. The camera fails at 1 s (no more sets: the
// newest ages), recovers at 2.5 s as a restarted tracker: sequence from 1, all-new track ids.
TEST(FusionCameras, FailedCameraGhostsEveryoneAndRecoveryReassociatesByPosition) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  const double dt = s.sim.dt;
  ScriptedCamera cam{"cam", dt};
  const float lanes[3] = {3.0f, 5.5f, 8.0f};
  const float speed[3] = {1.0f, 1.3f, 0.8f};
  const auto truth = [&](int k, double t) {
    return Vec2{2.0f + speed[k] * static_cast<float>(t), lanes[k]};
  };
  std::map<uint32_t, AgentId> agent_of;  // person -> agent, from the first tick
  std::map<uint32_t, Vec2> last;         // person -> agent position last tick
  float worst = 0.0f;
  size_t most_ghosts = 0;
  uint32_t id_base = 1;
  for (uint64_t tick = 0; tick < 5 * 60; ++tick) {
    const double t = static_cast<double>(tick) * dt;
    if (t >= 2.5 && id_base == 1) {
      id_base = 100;
      cam.sequence = 0;  // the restarted tracker counts from the start
    }
    if ((t < 1.0 || t >= 2.5) && tick % 3 == 0) {
      std::vector<TrackObs> tr;
      for (int k = 0; k < 3; ++k) {
        tr.push_back(track(id_base + static_cast<uint32_t>(k), truth(k, t), {speed[k], 0}));
      }
      cam.publish(tick, tr);
    }
    f.update(w, TickTracks{{cam.set(tick)}});
    ASSERT_EQ(f.people().size(), 3u) << "t " << t;
    most_ghosts = std::max(most_ghosts, f.ghost_count());
    for (const auto& p : f.people()) {
      if (tick == 0) agent_of[p.id] = p.agent;
      ASSERT_TRUE(agent_of.contains(p.id)) << "a new person at t " << t;
      EXPECT_EQ(agent_of[p.id], p.agent);
      const Vec2 at = *w.position(p.agent);
      if (last.contains(p.id)) worst = std::max(worst, dist(at, last[p.id]));
      last[p.id] = at;
    }
    w.step();
  }
  EXPECT_EQ(most_ghosts, 3u);
  EXPECT_EQ(f.ghost_count(), 0u);
  EXPECT_EQ(f.stats().appeared, 3u);
  EXPECT_EQ(f.stats().ghosted, 3u);
  EXPECT_EQ(f.stats().returned, 3u);
  EXPECT_EQ(f.stats().reassociated, 3u);
  EXPECT_LE(worst, kMaxJump);
  // Each person is back on its own lane's track.
  const double t_last = w.time() - dt;
  for (const auto& p : f.people()) {
    const Vec2 at = *w.position(p.agent);
    float best = 1e9f;
    for (int k = 0; k < 3; ++k) best = std::min(best, dist(at, truth(k, t_last)));
    EXPECT_LT(best, 0.02f) << "person " << p.id;
  }
}

// Two cameras whose fields overlap see one person with a 0.2 m calibration disagreement.
TEST(FusionCameras, OverlappingCamerasSeeOnePersonAtTheMeanAndHandItOver) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  const double dt = s.sim.dt;
  ScriptedCamera a{"a", dt}, b{"b", dt};
  const Vec2 v{1.0f, 0.0f};
  const auto truth = [&](double t) { return Vec2{4.0f + static_cast<float>(t), 6.0f}; };
  const Vec2 b_bias{0.0f, 0.2f};
  Vec2 before{};
  float worst = 0.0f;
  for (uint64_t tick = 0; tick < 4 * 60; ++tick) {
    const double t = static_cast<double>(tick) * dt;
    if (tick % 2 == 0) {
      // A sees the person until 2 s (it walks out of A's field), B from 0.5 s on.
      a.publish(tick, t < 2.0 ? std::vector{track(7, truth(t), v)} : std::vector<TrackObs>{});
      b.publish(tick,
                t >= 0.5 ? std::vector{track(3, truth(t) + b_bias, v)} : std::vector<TrackObs>{});
    }
    f.update(w, TickTracks{{b.set(tick), a.set(tick)}});  // any order of cameras
    ASSERT_EQ(f.people().size(), 1u) << "t " << t;
    const auto& p = f.people()[0];
    EXPECT_FALSE(p.ghost) << "t " << t;
    const Vec2 at = *w.position(p.agent);
    if (tick > 0) worst = std::max(worst, dist(at, before));
    before = at;
    if (t > 0.8 && t < 1.9) {  // both see it: the mean of the two
      EXPECT_EQ(p.cameras, 2u);
      EXPECT_EQ(p.camera_mask, 3u);
      EXPECT_LT(dist(at, truth(t) + 0.5f * b_bias), 1e-3f) << "t " << t;
    }
    if (t > 2.5) {  // handed over to B
      EXPECT_EQ(p.cameras, 1u);
      EXPECT_LT(dist(at, truth(t) + b_bias), 1e-3f) << "t " << t;
    }
    w.step();
  }
  EXPECT_EQ(f.stats().appeared, 1u);
  EXPECT_EQ(f.stats().merged, 1u);
  EXPECT_EQ(f.stats().handovers, 1u);
  EXPECT_EQ(f.stats().ghosted, 0u);
  EXPECT_LE(worst, kMaxJump);
  ASSERT_EQ(f.camera_names().size(), 2u);
  EXPECT_EQ(f.camera_names()[0], "a");  // cameras are processed by name
}

// Both cameras see two people 0.5 m apart (closer than merge_m): each B track goes to the
// nearer A person, one to one, and no two people are merged.
TEST(FusionCameras, OverlapAssignsNearestFirstOneToOne) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5}), track(2, {5.5f, 5})}}}});
  ASSERT_EQ(f.people().size(), 2u);
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5}), track(2, {5.5f, 5})}},
                          TrackSet{"b", 1, 0.0, {track(8, {5.1f, 5}), track(9, {5.45f, 5})}}}});
  ASSERT_EQ(f.people().size(), 2u);
  EXPECT_EQ(f.people()[0].cameras, 2u);
  EXPECT_EQ(f.people()[1].cameras, 2u);
  EXPECT_NEAR(f.people()[0].target.x, 5.05f, 1e-4f);
  EXPECT_NEAR(f.people()[1].target.x, 5.475f, 1e-4f);
  EXPECT_EQ(f.stats().merged, 2u);
}

// A second camera's track at the same place but walking the other way is someone else.
TEST(FusionCameras, DifferentVelocityIsNotMerged) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5}, {1, 0})}},
                          TrackSet{"b", 1, 0.0, {track(1, {5.2f, 5}, {-1, 0})}}}});
  EXPECT_EQ(f.people().size(), 2u);
  EXPECT_EQ(f.stats().merged, 0u);
}

// Two cameras seeing a person for the first time in the same tick: one person.
TEST(FusionCameras, NewPersonSeenByTwoCamerasAtOnceIsOnePerson) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5})}},
                          TrackSet{"b", 1, 0.0, {track(4, {5.3f, 5})}}}});
  ASSERT_EQ(f.people().size(), 1u);
  EXPECT_EQ(f.people()[0].cameras, 2u);
  EXPECT_EQ(f.stats().merged, 1u);
  EXPECT_EQ(w.count(AgentKind::Tracked), 1u);
}

// One of two cameras late: its person is still tracked by the other; both late: a ghost.
TEST(FusionCameras, LateCameraDropsOutOthersCarryOn) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5})}},
                          TrackSet{"b", 1, 0.0, {track(2, {5.1f, 5})}}}});
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.9, {track(1, {5, 5})}},
                          TrackSet{"b", 2, 0.0, {track(2, {5.1f, 5})}}}});
  ASSERT_EQ(f.people().size(), 1u);
  EXPECT_FALSE(f.people()[0].ghost);
  EXPECT_EQ(f.people()[0].cameras, 1u);
  EXPECT_EQ(f.stats().handovers, 1u);
  f.update(w, TickTracks{{TrackSet{"a", 1, 0.9, {track(1, {5, 5})}},
                          TrackSet{"b", 2, 0.9, {track(2, {5.1f, 5})}}}});
  EXPECT_TRUE(f.people()[0].ghost);
}

}  // namespace
}  // namespace throng::test
