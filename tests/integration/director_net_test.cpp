// The director against a real net::Server on loopback: players get a leader and a team and
// steer only their own (within the server's speed limit), operators' commands are applied or
// refused with a reason, and non-operators are refused by the network before the director.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "net_server_raw_client.hpp"
#include "net_test_world.hpp"
#include "support/scene_builder.hpp"
#include "throng/game/director.hpp"
#include "throng/net/world_bridge.hpp"

namespace throng::test {
namespace {

using protocol::OperatorOp;
using protocol::Role;
using namespace std::chrono_literals;

sim::SceneDesc walking_scene(uint32_t agents) {
  sim::SceneDesc s = test::walking_scene(agents, "director test");
  s.game.teams.size = 3;
  s.game.teams.disband_delay_s = 0.5f;
  return s;
}

void deliver(game::Director& d, net::Server& server) {
  game::Outbox out = d.take_outbox();
  for (const auto& e : out.events) server.publish_event(e);
  for (const auto& [session, r] : out.results) server.send_operator_result(session, r);
  for (const auto& [session, wire] : out.leaders) server.assign_leader(session, wire);
}

TEST(DirectorNetTest, PlayersGetALeaderAndATeamAndSteerOnlyTheirOwn) {
  const auto scene = walking_scene(0);  // nobody to recruit: teammates are spawned
  auto director = game::Director::create(scene, {2});
  ASSERT_TRUE(director.ok()) << director.error().message;
  game::Director& d = **director;
  auto server = start_server(scene);
  ASSERT_TRUE(server);
  const size_t before = d.world().size();

  // A real player over TCP: its PlayerJoined comes from take_commands(), its LeaderAssigned
  // goes back over the wire.
  RawClient player(server->port(), net::quantization_for(scene));
  ASSERT_TRUE(player.hello(Role::Player).welcome);
  std::vector<net::Command> cmds;
  const auto until = Clock::now() + 3s;
  while (cmds.empty() && Clock::now() < until) {
    cmds = server->take_commands();
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(cmds.size(), 1u);
  ASSERT_TRUE(std::holds_alternative<net::PlayerJoined>(cmds[0]));
  const uint32_t a = player.session();
  const uint32_t b = a + 1;  // a second player, joined directly
  cmds.push_back(net::PlayerJoined{b, "b"});
  d.tick(cmds, {});
  const game::Outbox out = d.take_outbox();
  ASSERT_EQ(out.leaders.size(), 2u);
  for (const auto& [session, wire] : out.leaders) server->assign_leader(session, wire);
  EXPECT_EQ(d.world().size(), before + 2 * 4);  // leader + 3 teammates each
  EXPECT_EQ(d.players().size(), 2u);
  const auto event = player.tcp.wait_for<protocol::Event>(3000ms);
  ASSERT_TRUE(event);
  EXPECT_EQ(event->kind, protocol::EventKind::LeaderAssigned);
  EXPECT_EQ(event->agent_id, out.leaders[0].second);

  const uint32_t la = out.leaders[0].second, lb = out.leaders[1].second;
  auto view = d.snapshot();
  const auto* leader_a = find(*view, la);
  const auto* leader_b = find(*view, lb);
  ASSERT_TRUE(leader_a && leader_b);
  EXPECT_EQ(leader_a->kind, static_cast<uint8_t>(protocol::WireKind::Remote));
  EXPECT_EQ(leader_a->flags & (protocol::kFlagPlayer | protocol::kFlagLeader),
            protocol::kFlagPlayer | protocol::kFlagLeader);
  EXPECT_NE(leader_a->team, 0);
  EXPECT_NE(leader_a->team, leader_b->team);
  EXPECT_EQ(std::count_if(view->agents.begin(), view->agents.end(),
                          [&](const auto& x) { return x.team == leader_a->team; }),
            4);

  // Player a pushes away from b for two seconds at full stick; b gives no input. The
  // server's limits hold: never faster than max_speed, never a jump.
  const auto q = net::quantization_for(scene);
  const float ax0 = q.x_of(*leader_a), ay0 = q.y_of(*leader_a);
  const float bx0 = q.x_of(*leader_b), by0 = q.y_of(*leader_b);
  float dx = ax0 - bx0, dy = ay0 - by0;
  const float dl = std::max(1e-3f, std::hypot(dx, dy));
  dx /= dl;
  dy /= dl;
  const auto in =
      protocol::ClientInput{static_cast<int16_t>(dx * 32767), static_cast<int16_t>(dy * 32767), 0};
  d.tick({net::PlayerInput{a, in}}, {});
  const sim::AgentId agent_a = *d.players().leader(a);
  sim::Vec2 last = *d.world().position(agent_a);
  float fastest = 0;
  for (int t = 0; t < 120; ++t) {
    d.tick({}, {});
    const sim::Vec2 now = *d.world().position(agent_a);
    fastest =
        std::max(fastest, std::sqrt(sim::dist2(now, last)) / static_cast<float>(scene.sim.dt));
    last = now;
  }
  view = d.snapshot();
  leader_a = find(*view, la);
  leader_b = find(*view, lb);
  const float a_along = (q.x_of(*leader_a) - ax0) * dx + (q.y_of(*leader_a) - ay0) * dy;
  const float b_moved = std::hypot(q.x_of(*leader_b) - bx0, q.y_of(*leader_b) - by0);
  EXPECT_GT(a_along, 2.0f) << "the steered leader did not walk where it was told";
  EXPECT_LE(fastest, scene.game.players.max_speed * 1.001f) << "faster than the server allows";
  EXPECT_LT(b_moved, 0.05f) << "the other player's leader moved";

  // Leaving removes the leader at once; its team returns to the crowd after the delay.
  d.tick({net::PlayerLeft{b}}, {});
  EXPECT_EQ(d.world().size(), before + 4 + 3);
  EXPECT_FALSE(find(*d.snapshot(), lb));
  EXPECT_FALSE(d.players().leader(b));
  for (int t = 0; t < 60; ++t) d.tick({}, {});
  view = d.snapshot();
  EXPECT_EQ(std::count_if(view->agents.begin(), view->agents.end(),
                          [&](const auto& x) { return x.team != 0; }),
            4);  // only a's team is left
  deliver(d, *server);
}

TEST(DirectorNetTest, OperatorCommandsAreAppliedOrRefusedWithAReason) {
  const auto scene = walking_scene(20);
  auto director = game::Director::create(scene, {1});
  ASSERT_TRUE(director.ok());
  game::Director& d = **director;
  uint32_t request = 0;
  const auto op = [&](OperatorOp o, int32_t arg = 0, float x = 0, float y = 0, float radius = 0,
                      float value = 0, std::string text = {}) {
    protocol::OperatorCommand c;
    c.request_id = ++request;
    c.op = o;
    c.arg = arg;
    c.x = x;
    c.y = y;
    c.radius = radius;
    c.value = value;
    c.text = std::move(text);
    d.tick({net::OperatorRequest{7, c}}, {});
    const game::Outbox out = d.take_outbox();
    EXPECT_EQ(out.results.size(), 1u);
    EXPECT_EQ(out.results.at(0).first, 7u);
    EXPECT_EQ(out.results.at(0).second.request_id, request);
    EXPECT_FALSE(out.results.at(0).second.message.empty());  // a reason either way
    return out.results.at(0).second;
  };
  EXPECT_TRUE(op(OperatorOp::Pause).ok);
  EXPECT_TRUE(d.paused());
  EXPECT_FALSE(op(OperatorOp::Pause).ok);  // already paused
  const uint64_t world_tick = d.world().tick();
  const uint32_t t0 = d.wire_tick();
  d.tick({}, {});  // paused: the world does not step, the wire tick still advances
  EXPECT_EQ(d.world().tick(), world_tick);
  EXPECT_EQ(d.wire_tick(), t0 + 1);
  EXPECT_TRUE(op(OperatorOp::Resume).ok);
  EXPECT_FALSE(d.paused());

  const size_t n = d.world().size();
  EXPECT_TRUE(op(OperatorOp::SpawnAgents, 25, 20, 15).ok);
  EXPECT_EQ(d.world().size(), n + 25);
  EXPECT_FALSE(op(OperatorOp::SpawnAgents, 5, 500, 15).ok);  // outside the scene
  EXPECT_FALSE(op(OperatorOp::SpawnAgents, 0, 20, 15).ok);   // nothing to spawn
  EXPECT_EQ(d.world().size(), n + 25);
  const uint32_t victim = d.snapshot()->agents.front().id;
  EXPECT_TRUE(op(OperatorOp::DespawnAgent, static_cast<int32_t>(victim)).ok);
  EXPECT_EQ(d.world().size(), n + 24);
  EXPECT_FALSE(find(*d.snapshot(), victim));
  EXPECT_FALSE(op(OperatorOp::DespawnAgent, static_cast<int32_t>(victim)).ok);  // gone

  // Spawned into a 2 m disc, removed by a 3 m disc around the same point.
  EXPECT_TRUE(op(OperatorOp::SpawnAgents, 10, 35, 25, 2.0f).ok);
  const size_t with = d.world().size();
  const auto removed = op(OperatorOp::DespawnArea, 0, 35, 25, 3.0f);
  EXPECT_TRUE(removed.ok);
  EXPECT_LE(d.world().size(), with - 10);
  EXPECT_FALSE(op(OperatorOp::DespawnArea, 0, 35, 25, 0.0f).ok);

  EXPECT_TRUE(op(OperatorOp::SetForceParam, 0, 0, 0, 0, 1500.0f, "A").ok);
  EXPECT_FLOAT_EQ(d.world().force_params().A, 1500.0f);
  const auto unknown = op(OperatorOp::SetForceParam, 0, 0, 0, 0, 1.0f, "nonsense");
  EXPECT_FALSE(unknown.ok);
  EXPECT_NE(unknown.message.find("tau"), std::string::npos) << unknown.message;  // lists them
  EXPECT_FALSE(op(OperatorOp::SetForceParam, 0, 0, 0, 0, -1.0f, "tau").ok);      // out of range
  EXPECT_FALSE(op(OperatorOp::SetForceParam, 0, 0, 0, 0, 3.0f, "cutoff").ok);    // fixed per world

  EXPECT_TRUE(op(OperatorOp::SetMode, 0, 0, 0, 0, 0, "herding").ok);
  EXPECT_EQ(d.modes().mode(), sim::GameMode::Herding);
  EXPECT_FALSE(op(OperatorOp::SetMode, 0, 0, 0, 0, 0, "party").ok);
  EXPECT_FALSE(op(OperatorOp::SetMode, 0, 0, 0, 0, 0, "evacuation").ok);  // no exits here
  EXPECT_FALSE(op(OperatorOp::MoveZone, 0, 10, 10, 0, 0, "nowhere").ok);

  // Reset: the scene's world again, with new wire ids, and ticks that keep increasing.
  const uint32_t before_reset = d.wire_tick();
  EXPECT_TRUE(op(OperatorOp::Reset).ok);
  EXPECT_EQ(d.world().size(), 20u);
  EXPECT_GE(d.wire_tick(), before_reset);
  EXPECT_EQ(d.resets(), 1u);
}

// Wire ids follow from the inputs alone, not from when snapshots were taken: an operator's
// DespawnAgent names an agent by the id a client saw, and a replay (which takes no snapshots)
// must remove the same agent.
TEST(DirectorNetTest, WireIdsDoNotDependOnSnapshots) {
  const auto scene = walking_scene(50);
  auto live = game::Director::create(scene, {1});
  auto replay = game::Director::create(scene, {1});
  ASSERT_TRUE(live.ok() && replay.ok());
  std::vector<net::Command> spawn{net::OperatorRequest{1, {}}};
  auto& op = std::get<net::OperatorRequest>(spawn[0]).command;
  op.request_id = 1;
  op.op = OperatorOp::SpawnAgents;
  op.arg = 20;
  op.x = 20;
  op.y = 15;
  (*live)->tick(spawn, {});
  (*replay)->tick(spawn, {});
  (void)(*live)->take_outbox();
  (void)(*replay)->take_outbox();
  uint32_t victim = 0;
  for (int t = 0; t < 30; ++t) {
    if (t % 3 == 0) victim = (*live)->snapshot()->agents.back().id;  // only live clients look
    (*live)->tick({}, {});
    (*replay)->tick({}, {});
  }
  protocol::OperatorCommand despawn;
  despawn.request_id = 2;
  despawn.op = OperatorOp::DespawnAgent;
  despawn.arg = static_cast<int32_t>(victim);
  (*live)->tick({net::OperatorRequest{1, despawn}}, {});
  (*replay)->tick({net::OperatorRequest{1, despawn}}, {});
  const auto a = (*live)->take_outbox(), b = (*replay)->take_outbox();
  ASSERT_EQ(a.results.size(), 1u);
  ASSERT_EQ(b.results.size(), 1u);
  EXPECT_TRUE(a.results[0].second.ok) << a.results[0].second.message;
  EXPECT_EQ(b.results[0].second.ok, a.results[0].second.ok);
  EXPECT_EQ((*replay)->state_hash(), (*live)->state_hash());
  EXPECT_EQ((*replay)->world().size(), (*live)->world().size());
}

// RelearnBackground is the cameras' (the server answers it): the director takes it with the
// other commands, so that it is recorded, answers nothing and leaves the world as it was.
TEST(DirectorNetTest, RelearnBackgroundLeavesTheWorldAlone) {
  const auto scene = walking_scene(30);
  auto with = game::Director::create(scene, {1});
  auto without = game::Director::create(scene, {1});
  ASSERT_TRUE(with.ok() && without.ok());
  protocol::OperatorCommand relearn;
  relearn.request_id = 3;
  relearn.op = OperatorOp::RelearnBackground;
  relearn.text = "floor";
  protocol::OperatorCommand every = relearn;
  every.text.clear();
  for (int t = 0; t < 60; ++t) {
    std::vector<net::Command> cmds;
    if (t == 5) cmds.push_back(net::OperatorRequest{7, relearn});
    if (t == 6) cmds.push_back(net::OperatorRequest{7, every});
    (*with)->tick(cmds, {});
    (*without)->tick({}, {});
    EXPECT_TRUE((*with)->take_outbox().results.empty()) << t;
    (void)(*without)->take_outbox();
    ASSERT_EQ((*with)->state_hash(), (*without)->state_hash()) << "tick " << t;
  }
  EXPECT_FALSE((*with)->paused());
  EXPECT_EQ((*with)->resets(), 0u);
}

// Welcome's scene: the goals and the capture zones (marked), and the whole team palette.
TEST(DirectorNetTest, SceneInfoListsCaptureZonesAndTheTeamPalette) {
  auto scene = walking_scene(0);
  scene.game.herding.zones.push_back({"pen", Area::make_rect({30, 20}, {36, 26}), 0});
  auto director = game::Director::create(scene, {1});
  ASSERT_TRUE(director.ok());
  const protocol::SceneInfo info = (*director)->scene_info();
  ASSERT_EQ(info.zones.size(), scene.goals.size() + 1);
  EXPECT_EQ(info.zones.back().name, std::string(game::kCaptureZonePrefix) + "pen");
  EXPECT_FLOAT_EQ(info.zones.back().min_x, 30.0f);
  ASSERT_EQ(info.teams.size(), 255u);
  EXPECT_EQ(info.teams.front().id, 1);
  EXPECT_EQ(info.teams.front().name, game::team_name(1));
  EXPECT_NE(info.teams[0].color_rgb, info.teams[1].color_rgb);
  // It fits a Welcome frame.
  protocol::Welcome w;
  w.scene = info;
  EXPECT_LT(protocol::encode_frame(w).size(), protocol::kMaxFrameBytes);
}

// Non-operators never reach the director: the network refuses them with a reason.
TEST(DirectorNetTest, OperatorCommandsFromOtherRolesAreRefused) {
  const auto scene = walking_scene(5);
  net::ServerConfig config;
  config.operator_secret = "s3cret";
  auto server = start_server(scene, config);
  ASSERT_TRUE(server);
  for (const Role role : {Role::Spectator, Role::Player}) {
    RawClient client(server->port(), net::quantization_for(scene));
    ASSERT_TRUE(client.hello(role).welcome);
    protocol::OperatorCommand c;
    c.request_id = 42;
    c.op = OperatorOp::Reset;
    client.tcp.send(c);
    const auto result = client.tcp.wait_for<protocol::OperatorResult>(3000ms);
    ASSERT_TRUE(result);
    EXPECT_FALSE(result->ok);
    EXPECT_EQ(result->request_id, 42u);
    EXPECT_FALSE(result->message.empty());
  }
  // A wrong operator secret is refused at the door.
  RawClient intruder(server->port(), net::quantization_for(scene));
  EXPECT_FALSE(intruder.hello(Role::Operator, "guess").welcome);
  const auto cmds = server->take_commands();
  EXPECT_TRUE(std::none_of(cmds.begin(), cmds.end(), [](const net::Command& c) {
    return std::holds_alternative<net::OperatorRequest>(c);
  }));
}

// Events go out only when something changes; a client that joins later still learns the mode
// and this round's scores, right after its Welcome (SPEC.md §3.5).
TEST(DirectorNetTest, ALateJoinerGetsTheModeAndThisRoundsScores) {
  const auto scene = walking_scene(0);
  auto server = start_server(scene);
  ASSERT_TRUE(server);
  const auto q = net::quantization_for(scene);
  RawClient early(server->port(), q);
  ASSERT_TRUE(early.hello(Role::Spectator).welcome);
  auto make = [](protocol::EventKind kind, int32_t value, uint32_t agent, std::string text) {
    protocol::Event e;
    e.kind = kind;
    e.value = value;
    e.agent_id = agent;
    e.text = std::move(text);
    return e;
  };
  using protocol::EventKind;
  server->publish_event(make(EventKind::ModeChange, 0, 0, "installation"));
  server->publish_event(make(EventKind::Score, 3, 2, "Blue"));  // before the mode below: gone
  server->publish_event(make(EventKind::ModeChange, 1, 0, "herding"));
  server->publish_event(make(EventKind::Score, 2, 2, "Blue"));  // before the round: gone
  server->publish_event(make(EventKind::RoundStarted, 2, 0, "round 2"));
  server->publish_event(make(EventKind::Score, 1, 4, "Green"));
  server->publish_event(make(EventKind::Score, 5, 2, "Blue"));
  server->publish_event(make(EventKind::Score, 6, 4, "Green"));  // replaces Green's 1
  server->publish_event(make(EventKind::Notice, 0, 0, "said once"));
  // The early client saw all of them, so the server has handled them all.
  for (int i = 0; i < 9; ++i) ASSERT_TRUE(early.tcp.wait_for<protocol::Event>(3000ms)) << i;

  RawClient late(server->port(), q);
  ASSERT_TRUE(late.hello(Role::Spectator).welcome);
  std::vector<protocol::Event> got;
  while (auto e = late.tcp.wait_for<protocol::Event>(500ms)) got.push_back(*e);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].kind, EventKind::ModeChange);
  EXPECT_EQ(got[0].text, "herding");
  EXPECT_EQ(got[1].kind, EventKind::Score);
  EXPECT_EQ(got[1].agent_id, 4u);
  EXPECT_EQ(got[1].value, 6);
  EXPECT_EQ(got[2].kind, EventKind::Score);
  EXPECT_EQ(got[2].agent_id, 2u);
  EXPECT_EQ(got[2].value, 5);
}

}  // namespace
}  // namespace throng::test
