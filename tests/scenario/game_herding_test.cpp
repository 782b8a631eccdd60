// Herding: a round with two scripted leaders (Remote agents moved by set_external_state): one
// walks its team into the capture zone, the other stays away. Expected winner, events in order,
// per-tick determinism.

#include <gtest/gtest.h>

#include "throng/game/herding.hpp"
#include "unit/game_support.hpp"

using namespace throng;
using namespace throng::test;

namespace {

sim::SceneDesc herding_scene(uint32_t target_score) {
  sim::SceneDesc s = room(40, 20);
  s.game.mode = sim::GameMode::Herding;
  s.game.teams.size = 3;
  s.game.teams.reform_delay_s = 1.0f;
  s.game.herding.zones.push_back({"pen", sim::Area::make_circle({30, 5}, 2.5f), 0});
  s.game.herding.zones.push_back({"reds", sim::Area::make_circle({8, 15}, 2.5f), 99});
  s.game.herding.round_seconds = 20.0f;
  s.game.herding.rounds = 1;
  s.game.herding.target_score = target_score;
  s.game.herding.captured_cooldown_s = 30.0f;
  return s;
}

struct Match {
  std::vector<GameEvent> events;
  std::vector<uint64_t> hashes;
  uint8_t team_a = 0, team_b = 0;
  std::vector<uint8_t> winners;
};

Match play(uint32_t target_score, double seconds) {
  const sim::SceneDesc s = herding_scene(target_score);
  World w = make_world(s);
  Teams teams(s.game.teams);
  Modes modes(s.game);
  // A walks to the pen and stands in it; B stands by the zone of team 99 (it cannot score
  // there) at the far side.
  Walker a{spawn_external(w, {10, 5}, AgentKind::Remote), {10, 5}, {{30, 5}}, 1.4f};
  Walker b{spawn_external(w, {6, 15}, AgentKind::Remote), {6, 15}, {{8, 15}}, 1.0f};
  Match r;
  r.team_a = *teams.add_leader(w, a.agent);
  r.team_b = *teams.add_leader(w, b.agent);
  for (uint64_t k = 0; k < ticks_for(w, seconds); ++k) {
    a.advance(w);
    b.advance(w);
    teams.update(w);
    auto ev = modes.update(w, teams, {});
    r.events.insert(r.events.end(), ev.begin(), ev.end());
    w.step();
    r.hashes.push_back(w.state_hash());
  }
  r.winners = modes.herding()->winners();
  return r;
}

}  // namespace

TEST(GameHerding, RoundEndsWithTheExpectedWinnerAndEventsInOrder) {
  const Match r = play(0, 22.0);
  using K = GameEvent::Kind;
  ASSERT_GE(r.events.size(), 4u);
  EXPECT_EQ(r.events.front().kind, K::RoundStarted);
  EXPECT_EQ(r.events.front().value, 1);
  int32_t last_a = 0;
  size_t ended = 0;
  for (size_t k = 1; k < r.events.size(); ++k) {
    const GameEvent& e = r.events[k];
    if (e.kind == K::Score) {
      EXPECT_EQ(ended, 0u) << "no score after the round ended";
      EXPECT_EQ(e.team, r.team_a) << "B never reaches a zone it may capture in";
      EXPECT_EQ(e.value, last_a + 1);
      last_a = e.value;
    } else if (e.kind == K::RoundEnded) {
      ended = k;
    }
  }
  EXPECT_GE(last_a, 3) << "the first team plus recruits after captures";
  ASSERT_NE(ended, 0u);
  EXPECT_EQ(r.events[ended].team, r.team_a);
  EXPECT_EQ(r.events[ended].value, 1);
  EXPECT_NE(r.events[ended].text.find("wins"), std::string::npos);
  EXPECT_EQ(r.events.back().kind, K::Notice);  // game over: rounds = 1
  EXPECT_EQ(r.winners, (std::vector<uint8_t>{r.team_a}));
}

TEST(GameHerding, TargetScoreEndsTheRoundEarly) {
  const Match r = play(2, 22.0);
  size_t scores = 0;
  double ended_at = -1;
  for (size_t k = 0; k < r.events.size(); ++k) {
    if (r.events[k].kind == GameEvent::Kind::Score) ++scores;
    if (r.events[k].kind == GameEvent::Kind::RoundEnded) {
      ended_at = static_cast<double>(k);
      EXPECT_EQ(r.events[k].team, r.team_a);
    }
  }
  EXPECT_GE(ended_at, 0.0);
  EXPECT_GE(scores, 2u);
  EXPECT_LE(scores, 3u);  // captures of one tick count together; then nothing more
}

TEST(GameHerding, SameInputsSameWorldEveryTick) {
  const Match r1 = play(0, 8.0);
  const Match r2 = play(0, 8.0);
  ASSERT_EQ(r1.hashes.size(), r2.hashes.size());
  for (size_t k = 0; k < r1.hashes.size(); ++k) ASSERT_EQ(r1.hashes[k], r2.hashes[k]) << k;
  EXPECT_EQ(r1.events, r2.events);
}
