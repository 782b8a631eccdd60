// Modes: switching (events, refusals, plans restored), zones moved at run time, herding round
// bookkeeping without agents (draws, round count, breaks).

#include <gtest/gtest.h>

#include "throng/game/evacuation.hpp"
#include "throng/game/herding.hpp"
#include "throng/game/installation.hpp"
#include "unit/game_support.hpp"

using namespace throng;
using namespace throng::test;

namespace {

// room(20, 10) plus two exits (west, east) with their sink plans, as the loader makes them.
sim::SceneDesc exits_room() {
  sim::SceneDesc s = room(20, 10);
  s.goals.push_back({"west", sim::Area::make_rect({0.2f, 4}, {1.2f, 6}), {}});
  s.goals.push_back({"east", sim::Area::make_rect({18.8f, 4}, {19.8f, 6}), {}});
  s.plans.push_back(make_plan("evacuate west", {1}, sim::PlanOrder::Sequence, sim::PlanEnd::Sink));
  s.plans.push_back(make_plan("evacuate east", {2}, sim::PlanOrder::Sequence, sim::PlanEnd::Sink));
  s.game.evacuation.exits = {1, 2};
  s.game.evacuation.exit_plans = {1, 2};
  s.game.herding.zones.push_back({"pen", sim::Area::make_circle({15, 5}, 1.5f), 0});
  return s;
}

}  // namespace

TEST(GameModes, SwitchEmitsModeChangedAndRestoresPlans) {
  const sim::SceneDesc s = exits_room();
  World w = make_world(s);
  std::vector<AgentId> crowd;
  for (int k = 0; k < 6; ++k)
    crowd.push_back(spawn_virtual(w, {3.0f + 2.5f * static_cast<float>(k), 3}));
  Teams teams(s.game.teams);
  Modes modes(s.game);
  EXPECT_EQ(modes.mode(), sim::GameMode::Installation);
  tick(w, teams, &modes);
  ASSERT_TRUE(modes.set_mode(w, teams, sim::GameMode::Evacuation).ok());
  auto ev = modes.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, GameEvent::Kind::ModeChanged);
  EXPECT_EQ(ev[0].value, static_cast<int32_t>(sim::GameMode::Evacuation));
  EXPECT_EQ(ev[0].text, "evacuation");
  ASSERT_NE(modes.evacuation(), nullptr);
  EXPECT_EQ(modes.installation(), nullptr);
  for (const AgentId a : crowd) {
    const uint32_t plan = *w.group_plan(*w.group_of(a));
    // Nearest exit: west for x < 10, east beyond.
    EXPECT_EQ(plan, w.position(a)->x < 10 ? 1u : 2u);
  }
  for (int k = 0; k < 30; ++k) tick(w, teams, &modes);
  EXPECT_TRUE(modes.set_mode(w, teams, sim::GameMode::Evacuation).ok());  // same: nothing
  EXPECT_TRUE(modes.take_events().empty());
  ASSERT_TRUE(modes.set_mode(w, teams, sim::GameMode::Herding).ok());
  ev = modes.take_events();
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, GameEvent::Kind::ModeChanged);
  EXPECT_EQ(ev[1].kind, GameEvent::Kind::RoundStarted);
  for (const AgentId a : crowd) {
    ASSERT_TRUE(w.alive(a));
    EXPECT_EQ(*w.group_plan(*w.group_of(a)), 0u) << "old plan back";
  }
}

TEST(GameModes, EvacuationNeedsExits) {
  sim::SceneDesc s = room(20, 10);
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  const sim::Status st = modes.set_mode(w, teams, sim::GameMode::Evacuation);
  EXPECT_EQ(st.code, sim::ErrorCode::InvalidArgument);
  EXPECT_EQ(modes.mode(), sim::GameMode::Installation);
  EXPECT_TRUE(modes.take_events().empty());
}

TEST(GameModes, MoveZoneChecksNameAndBounds) {
  const sim::SceneDesc s = exits_room();
  World w = make_world(s);
  Modes modes(s.game);
  EXPECT_EQ(modes.move_zone(w, "nope", {5, 5}).code, sim::ErrorCode::NotFound);
  EXPECT_EQ(modes.move_zone(w, "pen", {19.5f, 5}).code, sim::ErrorCode::OutOfBounds);
  EXPECT_EQ(modes.zones()[0].area.center.x, 15.0f);
  ASSERT_TRUE(modes.move_zone(w, "pen", {5, 6}).ok());
  EXPECT_EQ(modes.zones()[0].area.center.x, 5.0f);
  EXPECT_EQ(modes.zones()[0].area.center.y, 6.0f);
  EXPECT_EQ(modes.zones()[0].area.radius, 1.5f);
  const auto ev = modes.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, GameEvent::Kind::Notice);
}

TEST(GameModes, HerdingRoundsBreaksAndDraws) {
  sim::SceneDesc s = exits_room();
  s.game.mode = sim::GameMode::Herding;
  s.game.herding.round_seconds = 1.0f;
  s.game.herding.break_seconds = 0.5f;
  s.game.herding.rounds = 2;
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  std::vector<GameEvent> all;
  for (uint64_t k = 0; k < ticks_for(w, 3.5); ++k) {
    auto ev = tick(w, teams, &modes);
    all.insert(all.end(), ev.begin(), ev.end());
    if (k == ticks_for(w, 0.5)) {
      ASSERT_NE(modes.herding(), nullptr);
      EXPECT_EQ(modes.herding()->phase(), game::HerdingRules::Phase::Playing);
      EXPECT_NEAR(modes.herding()->time_left(w), 0.5, 0.05);
    }
  }
  using K = GameEvent::Kind;
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all[0].kind, K::RoundStarted);
  EXPECT_EQ(all[0].value, 1);
  EXPECT_EQ(all[1].kind, K::RoundEnded);
  EXPECT_EQ(all[1].team, 0);  // nobody scored: a draw
  EXPECT_EQ(all[2].kind, K::RoundStarted);
  EXPECT_EQ(all[2].value, 2);
  EXPECT_EQ(all[3].kind, K::RoundEnded);
  EXPECT_EQ(all[4].kind, K::Notice);
  EXPECT_EQ(modes.herding()->phase(), game::HerdingRules::Phase::Over);
  EXPECT_EQ(modes.herding()->winners(), (std::vector<uint8_t>{0, 0}));
  EXPECT_EQ(modes.herding()->round(), 2u);
}

TEST(GameModes, ForgetStartsTheModeAfresh) {
  sim::SceneDesc s = exits_room();
  s.game.mode = sim::GameMode::Herding;
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  EXPECT_EQ(tick(w, teams, &modes).size(), 1u);  // RoundStarted
  EXPECT_TRUE(tick(w, teams, &modes).empty());
  modes.forget();
  World w2 = make_world(s);
  const auto ev = tick(w2, teams, &modes);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, GameEvent::Kind::RoundStarted);
  EXPECT_EQ(ev[0].value, 1);
}
