// Evacuation: every group heads to its nearest exit; each agent that leaves is counted at its
// exit, and the counts add up to the agents gone. Teams keep following their leaders.

#include <gtest/gtest.h>

#include "throng/game/evacuation.hpp"
#include "unit/game_support.hpp"

using namespace throng;
using namespace throng::test;

TEST(GameEvacuation, CountsEveryAgentThroughEachExit) {
  sim::SceneDesc s = plaza(24, 12, 50);
  s.goals.push_back({"west", sim::Area::make_rect({0.2f, 5}, {1.2f, 7}), {}});
  s.goals.push_back({"east", sim::Area::make_rect({22.8f, 5}, {23.8f, 7}), {}});
  s.plans.push_back(make_plan("evacuate west", {4}, sim::PlanOrder::Sequence, sim::PlanEnd::Sink));
  s.plans.push_back(make_plan("evacuate east", {5}, sim::PlanOrder::Sequence, sim::PlanEnd::Sink));
  s.game.evacuation.exits = {4, 5};
  s.game.evacuation.exit_plans = {1, 2};
  s.game.evacuation.report_interval_s = 1.0f;
  s.game.mode = sim::GameMode::Evacuation;
  s.game.teams.size = 2;
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  Walker leader{spawn_external(w, {12, 6}), {12, 6}, {{12, 9}}, 1.0f};
  const uint8_t team = *teams.add_leader(w, leader.agent);
  const size_t start = w.count(AgentKind::Virtual);
  std::vector<GameEvent> flows;
  for (uint64_t k = 0; k < ticks_for(w, 40.0); ++k) {
    for (GameEvent& e : tick(w, teams, &modes, {&leader})) {
      if (e.kind == GameEvent::Kind::ExitFlow) flows.push_back(e);
    }
  }
  const game::EvacuationRules& ev = *modes.evacuation();
  const size_t left = w.count(AgentKind::Virtual);
  EXPECT_EQ(left, 2u) << "all but the leader's team have left";
  ASSERT_EQ(ev.totals().size(), 2u);
  EXPECT_GT(ev.totals()[0], 10u);
  EXPECT_GT(ev.totals()[1], 10u);
  EXPECT_EQ(ev.total(), start - left);
  EXPECT_EQ(ev.total(), w.stats().arrived);
  // Reports: one per exit per second, totals rising to the final count.
  ASSERT_GE(flows.size(), 2u * 39u);
  EXPECT_EQ(flows[flows.size() - 2].text, "west");
  EXPECT_EQ(flows.back().text, "east");
  EXPECT_EQ(static_cast<uint64_t>(flows[flows.size() - 2].value), ev.totals()[0]);
  EXPECT_EQ(static_cast<uint64_t>(flows.back().value), ev.totals()[1]);
  float peak = 0;
  for (const GameEvent& e : flows) peak = std::max(peak, e.rate);
  EXPECT_GT(peak, 0.5f);
  ASSERT_NE(teams.find(team), nullptr);
  EXPECT_EQ(teams.find(team)->members.size(), 2u) << "teams are not sent out";
}
