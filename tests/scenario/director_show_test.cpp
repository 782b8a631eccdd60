// The whole show through the director: players, an operator and a camera together give the
// same world at every tick on one thread and on two (record/replay relies on it), and an
// operator's Reset in the middle rebuilds the world with the player still playing, fusion
// starting afresh and wire ticks still moving forward.

#include <gtest/gtest.h>

#include "scenario/director_support.hpp"

namespace throng::test {
namespace {

using protocol::OperatorOp;

constexpr uint32_t kOperator = 90;

// A 36 x 24 m plaza: `crowd` agents wandering between four corners, two pens for herding.
SceneDesc show_scene(uint32_t crowd) {
  SceneDesc s = walled_scene("director show", {{0, 0}, {36, 24}});
  s.goals.push_back({"sw", Area::make_circle({3, 3}, 1.5f), std::nullopt});
  s.goals.push_back({"se", Area::make_circle({33, 3}, 1.5f), std::nullopt});
  s.goals.push_back({"ne", Area::make_circle({33, 21}, 1.5f), std::nullopt});
  s.goals.push_back({"nw", Area::make_circle({3, 21}, 1.5f), std::nullopt});
  s.plans.push_back(make_plan("roam", {0, 1, 2, 3}, sim::PlanOrder::Random));
  sim::GroupSizes groups;
  groups.sizes = {1, 2, 3};
  groups.weights = {0.5f, 0.3f, 0.2f};
  s.spawners.push_back(make_spawner("floor", Area::make_rect({2, 2}, {34, 22}), crowd, groups));
  s.game.mode = sim::GameMode::Installation;
  s.game.teams.size = 3;
  s.game.herding.zones.push_back({"pen", Area::make_circle({10, 12}, 2.5f), 0});
  s.game.herding.zones.push_back({"fold", Area::make_circle({26, 12}, 2.5f), 0});
  s.game.herding.round_seconds = 5.0f;
  s.game.herding.break_seconds = 1.0f;
  s.game.herding.rounds = 2;
  return s;
}

// The inputs of tick k: players 1 and 2 join at once, steer in circles (player 1 changes its
// mind every 15 ticks, by `twist`), an operator spawns agents, switches to herding, changes a
// force parameter, moves a pen and resets the world; player 2 leaves; a camera tracks two
// people walking.
struct Script {
  int twist = 0;
  int twist_from = 0;
  Camera cam{"cam", 1.0 / 60.0};

  std::vector<net::Command> commands(uint64_t k) {
    std::vector<net::Command> c;
    if (k == 0) {
      c.push_back(net::PlayerJoined{1, "one"});
      c.push_back(net::PlayerJoined{2, "two"});
    }
    if (k % 15 == 0) {
      const int turn = static_cast<int>(k / 15) + (static_cast<int>(k) >= twist_from ? twist : 0);
      const float a = 0.7f * static_cast<float>(turn);
      c.push_back(net::PlayerInput{1,
                                   {static_cast<int16_t>(std::lround(20000 * std::cos(a))),
                                    static_cast<int16_t>(std::lround(20000 * std::sin(a))), 0}});
      c.push_back(net::PlayerInput{2,
                                   {static_cast<int16_t>(std::lround(-15000 * std::sin(a))),
                                    static_cast<int16_t>(std::lround(15000 * std::cos(a))), 0}});
    }
    if (k == 100)
      c.push_back(net::OperatorRequest{kOperator, op(1, OperatorOp::SpawnAgents, 20, {18, 12})});
    if (k == 150) {
      c.push_back(
          net::OperatorRequest{kOperator, op(2, OperatorOp::SetMode, 0, {}, 0, 0, "herding")});
    }
    if (k == 200) {
      c.push_back(
          net::OperatorRequest{kOperator, op(3, OperatorOp::SetForceParam, 0, {}, 0, 1800, "A")});
    }
    if (k == 320) {
      c.push_back(
          net::OperatorRequest{kOperator, op(4, OperatorOp::MoveZone, 0, {12, 8}, 0, 0, "pen")});
    }
    if (k == 450) c.push_back(net::PlayerLeft{2});
    if (k == 520) c.push_back(net::OperatorRequest{kOperator, op(5, OperatorOp::Reset)});
    return c;
  }
  fusion::TickTracks tracks(uint64_t k) {
    const float t = static_cast<float>(k) / 60.0f;
    // The camera runs at 20 Hz, and stalls over ticks 240..330 (people become ghosts).
    if (k % 3 == 0 && (k < 240 || k > 330)) {
      cam.publish(k, {track(1, {4.0f + 1.1f * t, 6.0f}, {1.1f, 0}),
                      track(2, {30.0f, 20.0f - 0.9f * t}, {0, -0.9f})});
    }
    return cam.at(k);
  }
};

struct ShowRun {
  std::vector<uint64_t> hashes;
  std::vector<bool> results;  // operator results' ok, in order
  size_t events = 0;
  protocol::ViewPtr last_view;
};

ShowRun play(unsigned threads, int twist = 0, int twist_from = 0, uint64_t ticks = 600) {
  // 1100 agents: enough that the world splits its force and integration phases over both
  // threads (it keeps small worlds on one).
  Show show(show_scene(1100), threads);
  EXPECT_TRUE(show.director);
  Script script;
  script.twist = twist;
  script.twist_from = twist_from;
  ShowRun r;
  for (uint64_t k = 0; k < ticks; ++k) {
    show.tick(script.commands(k), script.tracks(k));
    r.hashes.push_back(show.d().state_hash());
  }
  for (const auto& [session, result] : show.results) r.results.push_back(result.ok);
  r.events = show.events.size();
  r.last_view = show.d().snapshot();
  EXPECT_EQ(show.d().world().thread_count(), threads);
  return r;
}

TEST(DirectorShow, SameInputsSameWorldEveryTickOnOneAndTwoThreads) {
  const ShowRun one = play(1);
  const ShowRun two = play(2);
  ASSERT_EQ(one.hashes.size(), two.hashes.size());
  for (size_t k = 0; k < one.hashes.size(); ++k) ASSERT_EQ(one.hashes[k], two.hashes[k]) << k;
  // Every operator command was carried out (so the script did what it says).
  EXPECT_EQ(one.results, (std::vector<bool>{true, true, true, true, true}));
  EXPECT_EQ(one.results, two.results);
  EXPECT_EQ(one.events, two.events);
  EXPECT_EQ(one.last_view->agents, two.last_view->agents);
  // The world really moved: hashes change from tick to tick.
  EXPECT_NE(one.hashes[100], one.hashes[101]);
  EXPECT_NE(one.hashes[598], one.hashes[599]);

  // Player 1 steering differently from tick 300: the same world up to there, another after.
  const ShowRun other = play(1, 1, 300, 330);
  for (size_t k = 0; k < 300; ++k) ASSERT_EQ(one.hashes[k], other.hashes[k]) << k;
  for (size_t k = 300; k < 330; ++k) EXPECT_NE(one.hashes[k], other.hashes[k]) << k;
}

// Reset while a player is connected and a camera keeps sending tracks.
TEST(DirectorShow, OperatorResetMidShowKeepsThePlayerAndRestartsFusion) {
  SceneDesc scene = show_scene(60);
  scene.game.teams.recruit_radius = 0.0f;  // teammates all spawned: the counts are exact
  const size_t crowd = 60;
  Show show(scene);
  ASSERT_TRUE(show.director);
  game::Director& d = show.d();
  Camera cam{"cam", scene.sim.dt};
  const auto person = [](double t) { return Vec2{4.0f + 1.0f * static_cast<float>(t), 6.0f}; };
  const Vec2 pv{1.0f, 0.0f};
  uint32_t last_tick = 0;
  uint32_t old_leader = 0, new_leader = 0;
  std::vector<uint32_t> old_wires;
  uint64_t old_person = 0;
  const uint64_t reset_at = 120;
  for (uint64_t k = 0; k < 300; ++k) {
    const double t = static_cast<double>(k) * scene.sim.dt;
    if (k % 2 == 0) cam.publish(k, {track(1, person(t), pv)});
    std::vector<net::Command> c;
    if (k == 0) c.push_back(net::PlayerJoined{5, "p"});
    if (k % 10 == 0) c.push_back(net::PlayerInput{5, {16000, 8000, 0}});
    if (k == reset_at) c.push_back(net::OperatorRequest{kOperator, op(9, OperatorOp::Reset)});
    show.tick(c, cam.at(k));
    const auto view = d.snapshot();
    EXPECT_GT(view->tick, last_tick) << "wire ticks never go backwards (tick " << k << ")";
    last_tick = view->tick;
    if (k == 0) {
      ASSERT_EQ(show.last.leaders.size(), 1u);
      old_leader = show.last.leaders[0].second;
    }
    if (k == reset_at - 1) {
      for (const auto& a : view->agents) old_wires.push_back(a.id);
      ASSERT_EQ(d.fusion().people().size(), 1u);
      old_person = d.fusion().people()[0].id;
    }
    if (k == reset_at) {
      ASSERT_EQ(show.last.results.size(), 1u);
      EXPECT_TRUE(show.last.results[0].second.ok) << show.last.results[0].second.message;
      EXPECT_EQ(d.resets(), 1u);
      // The player has a new leader, told this tick, with a wire id never seen before.
      ASSERT_EQ(show.last.leaders.size(), 1u);
      EXPECT_EQ(show.last.leaders[0].first, 5u);
      new_leader = show.last.leaders[0].second;
      EXPECT_NE(new_leader, old_leader);
      EXPECT_EQ(std::count(old_wires.begin(), old_wires.end(), new_leader), 0);
      EXPECT_FALSE(d.bridge().agent_of(old_leader));
      const auto* leader = on_wire(*view, new_leader);
      ASSERT_TRUE(leader);
      EXPECT_EQ(leader->kind, static_cast<uint8_t>(protocol::WireKind::Remote));
      EXPECT_TRUE(leader->flags & protocol::kFlagPlayer);
      // The scene's crowd again, plus the player's team, plus the person (tracks kept coming
      // in this very tick) with its team: nothing left over from the old world.
      const auto c2 = d.census();
      EXPECT_EQ(c2.remote, 1u);
      EXPECT_EQ(c2.ghosts, 0u);
      EXPECT_LE(c2.tracked, 1u);
      EXPECT_EQ(d.world().size(), crowd + (1 + 3) + c2.tracked * (1 + 3));
      EXPECT_EQ(wire_team_size(*view, leader->team), 1u + 3u);
      // "world reset" is said before anything of the new world.
      const auto reset = std::find_if(show.last.events.begin(), show.last.events.end(),
                                      [](const auto& e) { return e.text == "world reset"; });
      ASSERT_NE(reset, show.last.events.end());
      for (auto e = show.last.events.begin(); e != reset; ++e) {
        EXPECT_NE(e->kind, protocol::EventKind::TrackAppeared);
      }
    }
  }
  // Fusion restarted cleanly: the same track is one new person (a new person id, a new
  // wire id), tracked, on its track (the show's time, not the new world's, which restarted
  // at 0); no ghost left over, nothing lost.
  ASSERT_EQ(d.fusion().people().size(), 1u);
  const fusion::Person& p = d.fusion().people()[0];
  EXPECT_GT(p.id, old_person);
  EXPECT_FALSE(p.ghost);
  EXPECT_EQ(d.census().tracked, 1u);
  EXPECT_EQ(std::count(old_wires.begin(), old_wires.end(), d.bridge().wire_id(p.agent)), 0);
  EXPECT_LT(
      dist(*d.world().position(p.agent), person(static_cast<double>(d.ticks() - 1) * scene.sim.dt)),
      0.1f);
  EXPECT_EQ(count_kind(show.events, protocol::EventKind::TrackAppeared), 2u);
  EXPECT_EQ(count_kind(show.events, protocol::EventKind::TrackLost), 0u);
  EXPECT_EQ(d.world().size(), crowd + 2 * (1 + 3));
  // The player still steers its new leader (its input keeps coming).
  const auto leader = d.players().leader(5);
  ASSERT_TRUE(leader);
  EXPECT_EQ(d.bridge().wire_id(*leader), new_leader);
  EXPECT_GT(sim::length(*d.world().velocity(*leader)), 0.5f);
  EXPECT_EQ(d.teams().find(*d.teams().team_of(*leader))->members.size(), 3u);
}

}  // namespace
}  // namespace throng::test
