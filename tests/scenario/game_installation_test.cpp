// Installation: the curious gather on a ring around a visitor who stands still and go back to
// their plans when the visitor walks on; evading keeps the crowd further from a visitor than
// the same crowd without it (measured).

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "throng/game/installation.hpp"
#include "unit/game_support.hpp"

using namespace throng;
using namespace throng::test;

namespace {

sim::SceneDesc installation(sim::Reaction reaction) {
  sim::SceneDesc s = plaza(24, 24, 60);
  s.game.mode = sim::GameMode::Installation;
  s.game.installation.reaction = reaction;
  s.game.installation.still_seconds = 1.0f;
  s.game.installation.curious_max = 8;
  s.game.installation.curious_radius = 8.0f;
  s.game.installation.gather_distance = 1.6f;
  s.game.installation.evade_radius = 2.5f;
  return s;
}

}  // namespace

TEST(GameInstallation, CuriousGatherAroundAStandingVisitorAndLeaveWhenTheyWalk) {
  const sim::SceneDesc s = installation(sim::Reaction::Curious);
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  Walker visitor{spawn_external(w, {12, 12}), {12, 12}, {}, 1.2f};
  for (uint64_t k = 0; k < ticks_for(w, 0.9); ++k) tick(w, teams, &modes, {&visitor});
  EXPECT_EQ(modes.installation()->gathered(visitor.agent), 0u) << "not yet still long enough";
  for (uint64_t k = 0; k < ticks_for(w, 12.0); ++k) tick(w, teams, &modes, {&visitor});
  const std::vector<AgentId> ring = modes.installation()->gatherers(visitor.agent);
  ASSERT_EQ(ring.size(), 8u);
  // They stand on the ring at 1.6 m; the crowd walking through (about 5 agents within 2.5 m
  // of the middle at any time) jostles one or two of them.
  int on_ring = 0, slow = 0;
  float mean = 0.0f;
  for (const AgentId a : ring) {
    const float d = sim::length(*w.position(a) - visitor.position);
    EXPECT_LT(d, 4.0f);
    mean += d / static_cast<float>(ring.size());
    on_ring += d > 0.9f && d < 2.6f ? 1 : 0;
    slow += sim::length(*w.velocity(a)) < 0.5f ? 1 : 0;
    EXPECT_EQ(w.group_plan(*w.group_of(a)), sim::kNoPlan);  // standing on a point target
  }
  EXPECT_GE(on_ring, 6);
  EXPECT_GE(slow, 6);
  EXPECT_NEAR(mean, 1.8f, 0.6f);
  // The visitor walks off: every gatherer is released and wanders again.
  visitor.waypoints = {{20, 20}};
  for (uint64_t k = 0; k < ticks_for(w, 0.5); ++k) tick(w, teams, &modes, {&visitor});
  EXPECT_EQ(modes.installation()->gathered(visitor.agent), 0u);
  for (const AgentId a : ring) {
    ASSERT_TRUE(w.alive(a));
    EXPECT_EQ(w.group_plan(*w.group_of(a)), 0u) << "back on the roam plan (own or home group)";
  }
  for (uint64_t k = 0; k < ticks_for(w, 3.0); ++k) tick(w, teams, &modes, {&visitor});
  float moving = 0;
  for (const AgentId a : ring) moving += sim::length(*w.velocity(a)) > 0.3f ? 1.0f : 0.0f;
  EXPECT_GE(moving, 6.0f);
}

TEST(GameInstallation, SwitchingModeReleasesTheCurious) {
  sim::SceneDesc s = installation(sim::Reaction::Curious);
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  Walker visitor{spawn_external(w, {12, 12}), {12, 12}, {}, 1.2f};
  for (uint64_t k = 0; k < ticks_for(w, 4.0); ++k) tick(w, teams, &modes, {&visitor});
  const std::vector<AgentId> ring = modes.installation()->gatherers(visitor.agent);
  ASSERT_FALSE(ring.empty());
  ASSERT_TRUE(modes.set_mode(w, teams, sim::GameMode::Herding).ok());
  for (const AgentId a : ring) EXPECT_EQ(w.group_plan(*w.group_of(a)), 0u);
}

namespace {

// Mean number of free agents within 2.5 m of a visitor standing in the middle, per tick.
double crowding(bool evade) {
  const sim::SceneDesc s = installation(sim::Reaction::Evade);
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  Walker visitor{spawn_external(w, {12, 12}), {12, 12}, {{12, 12.5f}}, 0.1f};
  double sum = 0;
  uint64_t n = 0;
  for (uint64_t k = 0; k < ticks_for(w, 30.0); ++k) {
    tick(w, teams, evade ? &modes : nullptr, {&visitor});
    if (k < ticks_for(w, 3.0)) continue;
    for (size_t i = 0; i < w.size(); ++i) {
      if (w.kinds()[i] != AgentKind::Virtual) continue;
      const sim::Vec2 p{w.pos_x()[i], w.pos_y()[i]};
      sum += sim::length(p - visitor.position) < 2.5f ? 1.0 : 0.0;
    }
    ++n;
  }
  return sum / static_cast<double>(n);
}

}  // namespace

TEST(GameInstallation, EvadeKeepsTheCrowdAway) {
  const double without = crowding(false);
  const double with = crowding(true);
  EXPECT_GT(without, 0.5) << "the test must have agents passing the visitor";
  EXPECT_LT(with, 0.5 * without) << "with " << with << " without " << without;
  RecordProperty("crowding_without", std::to_string(without));
  RecordProperty("crowding_with", std::to_string(with));
  std::printf("mean agents within 2.5 m: without evade %.3f, with %.3f\n", without, with);
}

namespace {

// State hash after every tick: a visitor stands (curious gather), then walks off; evade alike.
std::vector<uint64_t> hashes(sim::Reaction reaction) {
  const sim::SceneDesc s = installation(reaction);
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  Walker visitor{spawn_external(w, {12, 12}), {12, 12}, {}, 1.2f};
  std::vector<uint64_t> out;
  for (uint64_t k = 0; k < ticks_for(w, 8.0); ++k) {
    if (k == ticks_for(w, 5.0)) visitor.waypoints = {{20, 20}};
    tick(w, teams, &modes, {&visitor});
    out.push_back(w.state_hash());
  }
  return out;
}

}  // namespace

TEST(GameInstallation, SameInputsSameWorldEveryTick) {
  for (const sim::Reaction r : {sim::Reaction::Curious, sim::Reaction::Evade}) {
    const std::vector<uint64_t> a = hashes(r), b = hashes(r);
    ASSERT_EQ(a.size(), b.size());
    for (size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], b[k]) << k;
  }
}
