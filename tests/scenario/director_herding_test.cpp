// Herding through the director, as the server plays it: two players join, one herds (walks
// to free agents, gathers a team, leads it into a pen, again), the other stands still. The
// clients hear RoundStarted, the herder's scores 1, 2, 3, ..., RoundEnded naming the herder's
// team, and game over; the final scores agree with the events.

#include <gtest/gtest.h>

#include "scenario/director_support.hpp"
#include "throng/game/herding.hpp"

namespace throng::test {
namespace {

using protocol::EventKind;

constexpr uint32_t kGood = 11, kIdle = 12;  // player sessions

// A 40 x 20 m room: a crowd of 24 standing round the middle, a pen at each end (any team).
SceneDesc herding_scene() {
  SceneDesc s = walled_scene("director herding", {{0, 0}, {40, 20}});
  s.goals.push_back({"middle", Area::make_circle({20, 10}, 3.0f), std::nullopt});
  s.plans.push_back(make_plan("stay", {0}));
  s.spawners.push_back(make_spawner("crowd", Area::make_rect({16, 6}, {24, 14}), 24));
  s.game.mode = sim::GameMode::Herding;
  s.game.teams.size = 3;
  s.game.teams.spawn_missing = false;  // teammates only from the crowd: herding is the game
  s.game.teams.reform_delay_s = 0.5f;
  s.game.herding.zones.push_back({"west pen", Area::make_circle({7, 10}, 2.5f), 0});
  s.game.herding.zones.push_back({"east pen", Area::make_circle({33, 10}, 2.5f), 0});
  s.game.herding.round_seconds = 30.0f;
  s.game.herding.rounds = 1;
  s.game.herding.captured_cooldown_s = 60.0f;  // a captured agent is out for the round
  return s;
}

// The herder's script: with a full team, to the nearest pen; with an empty one (all captured),
// to the nearest free agent; in between, keep going where it was going.
struct Herder {
  bool delivering = false;
  protocol::ClientInput input(game::Director& d, uint32_t session) {
    const sim::World& w = d.world();
    const AgentId leader = *d.players().leader(session);
    const Vec2 at = *w.position(leader);
    const auto team = d.teams().team_of(leader);
    const size_t members = team ? d.teams().find(*team)->members.size() : 0;
    if (members >= d.teams().desc().size) delivering = true;
    if (members == 0) delivering = false;
    std::optional<Vec2> to;
    if (delivering) {
      for (const sim::ZoneDesc& z : d.modes().zones()) {
        if (!to || dist(z.area.center, at) < dist(*to, at)) to = z.area.center;
      }
    } else {
      for (size_t i = 0; i < w.size(); ++i) {
        if (!d.teams().is_free(w, i)) continue;
        const Vec2 p{w.pos_x()[i], w.pos_y()[i]};
        if (!to || dist(p, at) < dist(*to, at)) to = p;
      }
    }
    if (!to) return {};
    return stick_towards(at, *to, 0.55f);  // ~1.4 m/s: the team keeps up
  }
};

TEST(DirectorHerding, ScriptedPlayersPlayARoundToAWinner) {
  const SceneDesc scene = herding_scene();
  Show show(scene);
  ASSERT_TRUE(show.director);
  game::Director& d = show.d();
  show.tick({net::PlayerJoined{kGood, "good"}, net::PlayerJoined{kIdle, "idle"}});
  ASSERT_EQ(show.leaders.size(), 2u);
  const AgentId good_leader = *d.players().leader(kGood);
  const AgentId idle_leader = *d.players().leader(kIdle);
  const uint8_t good = *d.teams().team_of(good_leader);
  const uint8_t idle = *d.teams().team_of(idle_leader);
  ASSERT_NE(good, idle);
  // Both were recruited in the crowd (the scene's only spawner is where players appear).
  EXPECT_EQ(d.teams().find(good)->members.size(), 3u);
  EXPECT_EQ(d.teams().find(idle)->members.size(), 3u);
  // The wire agrees: each leader carries its team id.
  const auto view = d.snapshot();
  ASSERT_TRUE(on_wire(*view, show.leaders[0].second));
  EXPECT_EQ(on_wire(*view, show.leaders[0].second)->team, good);
  EXPECT_EQ(on_wire(*view, show.leaders[1].second)->team, idle);

  Herder herder;
  const auto ticks =
      static_cast<int>(std::lround((scene.game.herding.round_seconds + 2.0) / scene.sim.dt));
  for (int k = 0; k < ticks; ++k) {
    show.tick({net::PlayerInput{kGood, herder.input(d, kGood)}});
  }

  // The outbox, in order: RoundStarted 1, the herder's scores counting up, RoundEnded with
  // the herder's team as value (SPEC §3.5: value = winning team), then game over.
  std::vector<protocol::Event> game;
  for (const protocol::Event& e : show.events) {
    if (e.kind == EventKind::RoundStarted || e.kind == EventKind::Score ||
        e.kind == EventKind::RoundEnded || e.kind == EventKind::Notice)
      game.push_back(e);
  }
  ASSERT_GE(game.size(), 4u);
  EXPECT_EQ(game.front().kind, EventKind::RoundStarted);
  EXPECT_EQ(game.front().value, 1);
  int32_t last = 0;
  size_t ended = 0;
  for (size_t k = 1; k < game.size(); ++k) {
    const protocol::Event& e = game[k];
    if (e.kind == EventKind::Score) {
      EXPECT_EQ(ended, 0u) << "a score after the round ended";
      // SPEC §3.5: Score's agent_id is the team id, value its new score, text its name.
      EXPECT_EQ(e.agent_id, good) << "only the herder's team reaches a pen";
      EXPECT_EQ(e.value, last + 1);
      EXPECT_EQ(e.text, game::team_name(good));
      last = e.value;
    } else if (e.kind == EventKind::RoundEnded && ended == 0) {
      ended = k;
    }
  }
  ASSERT_NE(ended, 0u) << "the round never ended";
  EXPECT_EQ(game[ended].value, good);
  EXPECT_NE(game[ended].text.find(game::team_name(good) + " wins"), std::string::npos)
      << game[ended].text;
  EXPECT_EQ(game.back().kind, EventKind::Notice);  // rounds = 1: game over
  EXPECT_EQ(game.back().text, "game over");
  // More than one trip to a pen with a team of three (measured: 6, two full trips in 30 s).
  EXPECT_GE(last, 4);

  const game::HerdingRules* h = d.modes().herding();
  ASSERT_TRUE(h);
  EXPECT_EQ(h->phase(), game::HerdingRules::Phase::Over);
  EXPECT_EQ(h->score(good), last);
  EXPECT_EQ(h->score(idle), 0);
  EXPECT_EQ(h->winners(), (std::vector<uint8_t>{good}));
  // The idle player's team never moved from the crowd, and is still whole.
  EXPECT_EQ(d.teams().find(idle)->members.size(), 3u);
}

}  // namespace
}  // namespace throng::test
