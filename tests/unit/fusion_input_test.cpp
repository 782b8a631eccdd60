// Fusion at its boundary: bad tracks are refused and counted, never enter the world; clear()
// and forget(); agents removed behind Fusion's back.

#include <gtest/gtest.h>

#include <limits>

#include "unit/fusion_support.hpp"

namespace throng::test {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(FusionInput, NonFiniteOutsideAndTooFastTracksAreRefusedOncePerSet) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  const std::vector<TrackObs> bad = {track(1, {kNaN, 5}),       track(2, {5, 5}, {kInf, 0}),
                                     track(3, {25, 5}),         track(4, {5, -0.1f}),
                                     track(5, {5, 5}, {20, 0}), track(6, {6, 6})};
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, bad}}});
  EXPECT_EQ(f.stats().rejected, 5u);
  ASSERT_EQ(f.people().size(), 1u);  // only track 6
  EXPECT_FLOAT_EQ(f.people()[0].target.x, 6.0f);
  EXPECT_EQ(w.count(AgentKind::Tracked), 1u);
  EXPECT_EQ(w.stats().rejected_inputs, 0u);  // nothing bad reached the world
  // The same set again (nothing new from the camera): not counted twice.
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.02, bad}}});
  EXPECT_EQ(f.stats().rejected, 5u);
  // A new set with the same faults: counted again.
  f.update(w, TickTracks{{TrackSet{"cam", 2, 0.0, bad}}});
  EXPECT_EQ(f.stats().rejected, 10u);
  EXPECT_EQ(w.count(AgentKind::Tracked), 1u);
}

TEST(FusionInput, DuplicateTrackIdsInOneSetAreRefused) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(1, {4, 4}), track(1, {9, 9})}}}});
  EXPECT_EQ(f.people().size(), 1u);
  EXPECT_EQ(f.stats().rejected, 1u);
  EXPECT_FLOAT_EQ(f.people()[0].target.x, 4.0f);  // the first one counts
}

TEST(FusionInput, NonFiniteAgeIsLateAndExtrapolationStaysInBounds) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.update(w, TickTracks{{TrackSet{"cam", 1, nan, {track(1, {4, 4})}}}});
  EXPECT_TRUE(f.people().empty());
  // 19.9 + 2 m/s x 0.3 s would be outside the 20 m floor: clamped onto its edge.
  f.update(w, TickTracks{{TrackSet{"cam", 2, 0.3, {track(2, {19.9f, 4}, {2, 0})}}}});
  ASSERT_EQ(f.people().size(), 1u);
  EXPECT_FLOAT_EQ(w.position(f.people()[0].agent)->x, 20.0f);
  EXPECT_EQ(w.stats().rejected_inputs, 0u);
}

TEST(FusionInput, ClearRemovesEveryAgentWithEvents) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(1, {4, 4}), track(2, {8, 4})}}}});
  ASSERT_EQ(w.count(AgentKind::Tracked), 2u);
  (void)f.take_events();
  f.clear(w);
  EXPECT_EQ(w.size(), 0u);
  EXPECT_TRUE(f.people().empty());
  const auto ev = f.take_events();
  EXPECT_EQ(count_events(ev, PersonEvent::Kind::Removed), 2u);
  EXPECT_EQ(f.stats().removed, 2u);
  // The same tracks again after a clear: new people (the bindings went with them).
  f.update(w, TickTracks{{TrackSet{"cam", 2, 0.0, {track(1, {4, 4})}}}});
  ASSERT_EQ(f.people().size(), 1u);
  EXPECT_EQ(f.people()[0].id, 3u);
}

TEST(FusionInput, ForgetDropsStateWithoutTouchingTheWorld) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(1, {4, 4})}}}});
  f.forget();
  EXPECT_TRUE(f.people().empty());
  EXPECT_TRUE(f.take_events().empty());
  EXPECT_EQ(w.count(AgentKind::Tracked), 1u);  // the old world still has it; not ours now
  World fresh = make_world(s);
  f.update(fresh, TickTracks{{TrackSet{"cam", 1, 0.0, {track(1, {4, 4})}}}});
  EXPECT_EQ(f.people().size(), 1u);
  EXPECT_EQ(fresh.count(AgentKind::Tracked), 1u);
}

TEST(FusionInput, AgentRemovedElsewhereIsARemovedPerson) {
  const SceneDesc s = fusion_scene();
  World w = make_world(s);
  Fusion f(s.fusion, s);
  f.update(w, TickTracks{{TrackSet{"cam", 1, 0.0, {track(1, {4, 4})}}}});
  const AgentId a = f.people()[0].agent;
  (void)f.take_events();
  ASSERT_TRUE(w.despawn(a).ok());  // e.g. an operator's DespawnArea
  f.update(w, TickTracks{});       // the camera is silent this tick
  EXPECT_TRUE(f.people().empty());
  EXPECT_FALSE(f.is_person(a));
  const auto ev = f.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, PersonEvent::Kind::Removed);
}

}  // namespace
}  // namespace throng::test
