// Teams: recruitment (nearest free agents first, then spawned), idempotent add/remove,
// disband after the delay, cancelled disband, reform after losses, team ids, palette.

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "unit/game_support.hpp"

using namespace throng;
using namespace throng::test;

namespace {

sim::TeamsDesc desc(uint32_t size = 4) {
  sim::TeamsDesc d;
  d.size = size;
  d.recruit_radius = 6.0f;
  d.disband_delay_s = 2.0f;
  d.reform_delay_s = 1.0f;
  return d;
}

bool contains(const std::vector<AgentId>& v, AgentId a) {
  return std::find(v.begin(), v.end(), a) != v.end();
}

}  // namespace

TEST(GameTeams, RecruitsNearestFreeAgentsFirstThenSpawns) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  const AgentId near1 = spawn_virtual(w, {12, 10});
  const AgentId near2 = spawn_virtual(w, {10, 14});
  const AgentId far = spawn_virtual(w, {25, 25});  // beyond recruit_radius
  Teams teams(desc(4));
  auto id = teams.add_leader(w, leader);
  ASSERT_TRUE(id.ok());
  EXPECT_GE(*id, 1);
  ASSERT_EQ(teams.teams().size(), 1u);
  const game::Team& t = teams.teams()[0];
  ASSERT_EQ(t.members.size(), 4u);
  EXPECT_EQ(t.recruited, 2u);
  EXPECT_EQ(t.spawned, 2u);
  EXPECT_EQ(t.members[0], near1);  // nearest first: 2 m, then 4 m
  EXPECT_EQ(t.members[1], near2);
  EXPECT_FALSE(contains(t.members, far));
  EXPECT_FALSE(teams.team_of(far).has_value());
  const sim::GroupId g = *w.group_of(leader);
  EXPECT_EQ(*w.group_leader(g), leader);
  EXPECT_EQ(w.group_size(g), 5u);
  EXPECT_EQ(teams.team_of_group(g), *id);
  for (const AgentId m : t.members) {
    EXPECT_EQ(w.group_of(m), g);
    EXPECT_EQ(teams.team_of(m), *id);
    // Spawned ones stand within the follow distance (plus margin) of the leader.
    EXPECT_LT(std::sqrt(sim::dist2(*w.position(m), *w.position(leader))), 6.0f);
  }
  EXPECT_EQ(teams.team_of(leader), *id);
  EXPECT_EQ(w.count(AgentKind::Virtual), 5u);
}

TEST(GameTeams, NoSpawnWhenSpawnMissingIsOffAndRecruitsLater) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  sim::TeamsDesc d = desc(3);
  d.spawn_missing = false;
  Teams teams(d);
  ASSERT_TRUE(teams.add_leader(w, leader).ok());
  EXPECT_TRUE(teams.teams()[0].members.empty());
  // A free agent walks up (placed near); it is recruited at the next reform time, not before.
  const AgentId newcomer = spawn_virtual(w, {11, 11}, sim::kNoPlan);
  teams.update(w);
  EXPECT_TRUE(teams.teams()[0].members.empty());
  for (uint64_t k = 0; k < ticks_for(w, 1.05); ++k) tick(w, teams, nullptr);
  ASSERT_EQ(teams.teams()[0].members.size(), 1u);
  EXPECT_EQ(teams.teams()[0].members[0], newcomer);
}

TEST(GameTeams, ExcludedAndLedAgentsAreNotFree) {
  World w = make_world(room(30, 30));
  const AgentId a = spawn_external(w, {10, 10});
  const AgentId b = spawn_external(w, {20, 20});
  const AgentId ghost = spawn_virtual(w, {11, 10}, sim::kNoPlan);
  sim::TeamsDesc d = desc(2);
  d.spawn_missing = false;
  Teams teams(d);
  teams.set_excluded([&](AgentId x) { return x == ghost; });
  ASSERT_TRUE(teams.add_leader(w, a).ok());
  EXPECT_TRUE(teams.teams()[0].members.empty());
  // Another team's teammates are not free either.
  const AgentId free1 = spawn_virtual(w, {20, 21}, sim::kNoPlan);
  ASSERT_TRUE(teams.add_leader(w, b).ok());
  ASSERT_EQ(teams.find(*teams.team_of(b))->members.size(), 1u);
  w.set_external_state(a, {20, 19}, {0, 0});  // a walks over to b's team
  for (uint64_t k = 0; k < ticks_for(w, 1.2); ++k) tick(w, teams, nullptr);
  EXPECT_TRUE(teams.find(*teams.team_of(a))->members.empty());
  EXPECT_EQ(teams.team_of(free1), teams.team_of(b));
}

TEST(GameTeams, AddAndRemoveAreIdempotent) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  Teams teams(desc(2));
  const uint8_t id = *teams.add_leader(w, leader);
  EXPECT_EQ(*teams.add_leader(w, leader), id);
  EXPECT_EQ(teams.teams().size(), 1u);
  EXPECT_EQ(teams.teams()[0].members.size(), 2u);
  EXPECT_TRUE(teams.has_leader(leader));
  teams.remove_leader(w, leader);
  const double at = teams.teams()[0].disband_at;
  for (int k = 0; k < 30; ++k) tick(w, teams, nullptr);
  teams.remove_leader(w, leader);  // does not extend the delay
  EXPECT_EQ(teams.teams()[0].disband_at, at);
  EXPECT_FALSE(teams.has_leader(leader));
  teams.remove_leader(w, spawn_external(w, {1, 1}));  // not a leader: nothing
  EXPECT_EQ(teams.teams().size(), 1u);
  EXPECT_FALSE(teams.add_leader(w, AgentId{999, 0}).ok());
}

TEST(GameTeams, DisbandsAfterTheDelayIntoTheCrowd) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  const AgentId free1 = spawn_virtual(w, {12, 10});  // recruited; the third is spawned
  const AgentId free2 = spawn_virtual(w, {10, 12});
  Teams teams(desc(3));
  const uint8_t id = *teams.add_leader(w, leader);
  const std::vector<AgentId> members = teams.teams()[0].members;
  const std::vector<AgentId> made = teams.teams()[0].made;
  ASSERT_EQ(made.size(), 1u);
  const sim::GroupId g = *w.group_of(leader);
  teams.remove_leader(w, leader);
  for (uint64_t k = 0; k < ticks_for(w, 1.9); ++k) tick(w, teams, nullptr);
  ASSERT_EQ(teams.teams().size(), 1u);  // still within the 2 s delay
  for (const AgentId m : members) EXPECT_EQ(w.group_of(m), g);
  for (uint64_t k = 0; k < ticks_for(w, 0.2); ++k) tick(w, teams, nullptr);
  EXPECT_TRUE(teams.teams().empty());
  EXPECT_FALSE(teams.team_of(leader).has_value());
  // The recruited go back to the crowd, each on its own; the one the team spawned leaves with
  // it (a long show must not grow the crowd with every visitor).
  std::set<sim::GroupId> groups;
  for (const AgentId m : {free1, free2}) {
    EXPECT_FALSE(teams.team_of(m).has_value());
    const sim::GroupId mg = *w.group_of(m);
    EXPECT_NE(mg, g);
    EXPECT_EQ(w.group_plan(mg), 0u);  // the crowd plan: the scene's first
    EXPECT_FALSE(w.group_leader(mg).has_value());
    groups.insert(mg);
  }
  EXPECT_EQ(groups.size(), 2u);  // each on its own
  EXPECT_FALSE(w.alive(made[0]));
  EXPECT_FALSE(teams.find(id));
}

TEST(GameTeams, ReturningLeaderKeepsTheTeam) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  Teams teams(desc(3));
  const uint8_t id = *teams.add_leader(w, leader);
  const std::vector<AgentId> members = teams.teams()[0].members;
  teams.remove_leader(w, leader);
  // Fusion turns the lost person into a ghost (virtual), then the track comes back.
  ASSERT_TRUE(w.set_kind(leader, AgentKind::Virtual).ok());
  for (uint64_t k = 0; k < ticks_for(w, 1.5); ++k) tick(w, teams, nullptr);
  ASSERT_TRUE(w.set_kind(leader, AgentKind::Tracked).ok());
  EXPECT_EQ(*teams.add_leader(w, leader), id);
  EXPECT_TRUE(teams.has_leader(leader));
  for (uint64_t k = 0; k < ticks_for(w, 3.0); ++k) tick(w, teams, nullptr);
  ASSERT_EQ(teams.teams().size(), 1u);
  EXPECT_EQ(teams.teams()[0].members, members);
}

TEST(GameTeams, VanishedLeaderDisbandsAfterTheDelay) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  Teams teams(desc(2));
  ASSERT_TRUE(teams.add_leader(w, leader).ok());
  ASSERT_TRUE(w.despawn(leader).ok());
  for (uint64_t k = 0; k < ticks_for(w, 1.0); ++k) tick(w, teams, nullptr);
  EXPECT_EQ(teams.teams().size(), 1u);
  for (uint64_t k = 0; k < ticks_for(w, 1.2); ++k) tick(w, teams, nullptr);
  EXPECT_TRUE(teams.teams().empty());
}

TEST(GameTeams, ReformsAfterLossesButNotWithTheReleased) {
  World w = make_world(room(30, 30));
  const AgentId leader = spawn_external(w, {10, 10});
  Teams teams(desc(3));
  ASSERT_TRUE(teams.add_leader(w, leader).ok());
  const AgentId captured = teams.teams()[0].members[0];
  const AgentId dead = teams.teams()[0].members[1];
  ASSERT_TRUE(teams.release(w, captured, 30.0f).ok());
  EXPECT_FALSE(teams.release(w, captured).ok());  // no longer a teammate
  ASSERT_TRUE(w.despawn(dead).ok());
  EXPECT_FALSE(teams.team_of(captured).has_value());
  EXPECT_EQ(w.group_plan(*w.group_of(captured)), 0u);
  tick(w, teams, nullptr);
  EXPECT_EQ(teams.teams()[0].members.size(), 1u);
  for (uint64_t k = 0; k < ticks_for(w, 0.9); ++k) tick(w, teams, nullptr);
  EXPECT_EQ(teams.teams()[0].members.size(), 1u);  // reform_delay 1 s
  for (uint64_t k = 0; k < ticks_for(w, 0.2); ++k) tick(w, teams, nullptr);
  ASSERT_EQ(teams.teams()[0].members.size(), 3u);
  EXPECT_FALSE(contains(teams.teams()[0].members, captured));  // cooling down, though near
  EXPECT_EQ(teams.teams()[0].spawned, 5u);
}

TEST(GameTeams, IdsAreReusedOnlyAfterDisband) {
  World w = make_world(room(30, 30));
  sim::TeamsDesc d = desc(0);
  d.disband_delay_s = 0.5f;
  Teams teams(d);
  const AgentId a = spawn_external(w, {5, 5});
  const AgentId b = spawn_external(w, {10, 5});
  const uint8_t ia = *teams.add_leader(w, a);
  const uint8_t ib = *teams.add_leader(w, b);
  EXPECT_NE(ia, ib);
  teams.remove_leader(w, a);
  const AgentId c = spawn_external(w, {15, 5});
  const uint8_t ic = *teams.add_leader(w, c);
  EXPECT_NE(ic, ia);  // a's team is still disbanding
  EXPECT_NE(ic, ib);
  // 255 ids at most.
  std::set<uint8_t> ids{ia, ib, ic};
  for (int k = 0; k < 252; ++k) {
    const AgentId x = spawn_external(w, {1.0f + 0.1f * static_cast<float>(k), 20});
    auto id = teams.add_leader(w, x);
    ASSERT_TRUE(id.ok()) << k;
    ids.insert(*id);
  }
  EXPECT_EQ(ids.size(), 255u);
  EXPECT_EQ(ids.count(0), 0u);
  EXPECT_EQ(teams.add_leader(w, spawn_external(w, {2, 25})).error().code, sim::ErrorCode::Capacity);
  for (uint64_t k = 0; k < ticks_for(w, 0.6); ++k) tick(w, teams, nullptr);
  auto again = teams.add_leader(w, spawn_external(w, {3, 25}));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, ia);  // the only free id: a's, now that it disbanded
}

TEST(GameTeams, ForgetDropsEverything) {
  World w = make_world(room(30, 30));
  Teams teams(desc(2));
  const AgentId a = spawn_external(w, {5, 5});
  ASSERT_TRUE(teams.add_leader(w, a).ok());
  teams.forget();
  EXPECT_TRUE(teams.teams().empty());
  EXPECT_FALSE(teams.team_of(a).has_value());
}

TEST(GameTeams, PaletteIsFixedAndDistinct) {
  std::set<uint32_t> colours;
  for (int id = 1; id <= 255; ++id) {
    const uint32_t c = game::team_color(static_cast<uint8_t>(id));
    EXPECT_LE(c, 0xFFFFFFu);
    if (id <= 12) colours.insert(c);
    EXPECT_FALSE(game::team_name(static_cast<uint8_t>(id)).empty());
  }
  EXPECT_EQ(colours.size(), 12u);
  EXPECT_EQ(game::team_color(1), 0xE69F00u);
  EXPECT_EQ(game::team_name(1), "Orange");
  EXPECT_EQ(game::team_name(40), "Team 40");
}
