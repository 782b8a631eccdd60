// Team formation: the group force forms a leader's teammates around and behind a walking
// leader, and around a standing one [M2010; params.hpp follow_distance].

#include <gtest/gtest.h>

#include "unit/game_support.hpp"

using namespace throng;
using namespace throng::test;

TEST(GameFormation, TeammatesFollowAroundAndBehindAWalkingLeader) {
  World w = make_world(room(40, 20));
  sim::TeamsDesc d;
  d.size = 4;
  Teams teams(d);
  Walker leader{spawn_external(w, {5, 10}), {5, 10}, {{35, 10}}, 1.2f};
  ASSERT_TRUE(teams.add_leader(w, leader.agent).ok());
  const std::vector<AgentId> members = teams.teams()[0].members;
  ASSERT_EQ(members.size(), 4u);
  double behind_sum = 0.0;
  float worst = 0.0f;
  int samples = 0;
  for (uint64_t k = 0; k < ticks_for(w, 20.0); ++k) {
    tick(w, teams, nullptr, {&leader});
    if (k < ticks_for(w, 5.0) || k % 30 != 0) continue;  // after forming, twice a second
    for (const AgentId m : members) {
      const sim::Vec2 rel = *w.position(m) - leader.position;
      worst = std::max(worst, sim::length(rel));
      behind_sum += rel.x;  // the leader walks +x
      ++samples;
    }
  }
  EXPECT_LT(worst, 4.0f) << "every teammate within a few metres of the leader";
  EXPECT_LT(behind_sum / samples, -0.5) << "on average behind the leader";
  // The leader stands at the end: the team stands around it at about follow_distance.
  for (uint64_t k = 0; k < ticks_for(w, 10.0); ++k) tick(w, teams, nullptr, {&leader});
  for (const AgentId m : members) {
    const float d2 = sim::length(*w.position(m) - leader.position);
    EXPECT_GT(d2, 0.5f);
    EXPECT_LT(d2, 3.0f);
    EXPECT_LT(sim::length(*w.velocity(m)), 0.3f);
  }
}
