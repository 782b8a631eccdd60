// throng-client's frame building from what the network library holds: the floor plan from
// SceneInfo, one instance per agent with this client's marks, the HUD's counts (a ghost is
// Tracked with the ghost flag), whom the camera follows, and the stick on the wire.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "world_frame.hpp"

namespace {

using namespace throng;
using client::RenderAgent;
using client_app::Marks;
using render::AgentInstance;

constexpr uint8_t kVirtual = 0, kTracked = 1, kRemote = 2;

RenderAgent agent(uint32_t id, uint8_t kind, uint8_t flags = 0, float x = 0, float y = 0) {
  RenderAgent a;
  a.id = id;
  a.kind = kind;
  a.flags = flags;
  a.x = x;
  a.y = y;
  a.heading = 0.5f;
  a.team = 3;
  return a;
}

TEST(ClientAppFrame, FloorPlanCopiesTheScene) {
  protocol::SceneInfo s;
  s.name = "plaza";
  s.min_x = -1;
  s.min_y = -2;
  s.max_x = 50;
  s.max_y = 40;
  s.walls = {{0, 0, 10, 0}, {10, 0, 10, 5}};
  s.zones = {{"capture: north", 1, 2, 3, 4}};
  s.teams = {{1, "red", 0xff0000}, {2, "blue", 0x0000ff}};
  const auto p = client_app::floor_plan(s);
  EXPECT_EQ(p.name, "plaza");
  EXPECT_FLOAT_EQ(p.min_x, -1);
  EXPECT_FLOAT_EQ(p.max_y, 40);
  ASSERT_EQ(p.walls.size(), 2u);
  EXPECT_FLOAT_EQ(p.walls[1].by, 5);
  ASSERT_EQ(p.zones.size(), 1u);
  EXPECT_EQ(p.zones[0].name, "capture: north");
  EXPECT_FLOAT_EQ(p.zones[0].max_x, 3);
  ASSERT_EQ(p.teams.size(), 2u);
  EXPECT_EQ(p.teams[1].id, 2);
  EXPECT_EQ(p.teams[1].color_rgb, 0x0000ffu);
}

TEST(ClientAppFrame, PlanCacheKeepsThePlanUntilTheSceneChanges) {
  client_app::PlanCache cache;
  EXPECT_EQ(cache.update(std::nullopt), nullptr);
  protocol::Welcome w;
  w.scene.name = "a";
  w.scene.max_x = 10;
  const auto* first = cache.update(w);
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->name, "a");
  // Reconnecting: no Welcome for now, the floor stays.
  EXPECT_EQ(cache.update(std::nullopt), first);
  w.scene.name = "b";
  ASSERT_NE(cache.update(w), nullptr);
  EXPECT_EQ(cache.plan()->name, "b");
}

TEST(ClientAppFrame, InstancesCarryTheAgentsAndTheMarks) {
  const std::vector<RenderAgent> agents{agent(7, kVirtual, 0, 1, 2),
                                        agent(9, kTracked, render::kAgentLeader, 3, 4),
                                        agent(11, kRemote, render::kAgentLeader)};
  std::vector<AgentInstance> out(5);  // stale content from the last frame
  client_app::build_instances(agents, Marks{11, 9}, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].id, 7u);
  EXPECT_FLOAT_EQ(out[0].x, 1);
  EXPECT_FLOAT_EQ(out[0].y, 2);
  EXPECT_FLOAT_EQ(out[0].heading, 0.5f);
  EXPECT_EQ(out[0].team, 3);
  EXPECT_EQ(out[0].mark, 0);
  EXPECT_EQ(out[1].kind, kTracked);
  EXPECT_EQ(out[1].flags, render::kAgentLeader);
  EXPECT_EQ(out[1].mark, render::kMarkFollowed);
  EXPECT_EQ(out[2].mark, render::kMarkOwnLeader);
  // Both marks on one agent (a player following its own leader).
  client_app::build_instances(agents, Marks{11, 11}, out);
  EXPECT_EQ(out[2].mark, render::kMarkOwnLeader | render::kMarkFollowed);
  EXPECT_EQ(client_app::find_instance(out, 9), &out[1]);
  EXPECT_EQ(client_app::find_instance(out, 8), nullptr);
}

TEST(ClientAppFrame, CountsKindsWithGhostsApart) {
  std::vector<RenderAgent> agents;
  for (uint32_t i = 0; i < 5; ++i) agents.push_back(agent(i, kVirtual));
  agents.push_back(agent(10, kTracked, render::kAgentLeader));
  agents.push_back(agent(11, kTracked, render::kAgentLeader | render::kAgentGhost));
  agents.push_back(agent(12, kTracked, render::kAgentGhost));
  agents.push_back(agent(13, kRemote, render::kAgentPlayer));
  agents.push_back(agent(14, 9));  // an unknown kind counts nowhere
  std::vector<AgentInstance> inst;
  client_app::build_instances(agents, {}, inst);
  render::Hud hud;
  client_app::count_kinds(inst, hud);
  EXPECT_EQ(hud.virtual_agents, 5u);
  EXPECT_EQ(hud.tracked_agents, 1u);
  EXPECT_EQ(hud.ghosts, 2u);
  EXPECT_EQ(hud.remote_agents, 1u);
  EXPECT_EQ(hud.people, 3u);
}

TEST(ClientAppFrame, FollowsTheOwnLeaderThenWhomItFollowedThenATrackedLeader) {
  const uint32_t none = protocol::kNoAgent;
  std::vector<RenderAgent> agents{agent(1, kVirtual), agent(20, kTracked, render::kAgentLeader),
                                  agent(8, kTracked, render::kAgentLeader | render::kAgentGhost),
                                  agent(15, kTracked, render::kAgentLeader),
                                  agent(30, kRemote, render::kAgentLeader)};
  EXPECT_EQ(client_app::choose_followed(agents, 30, none), 30u);  // own leader wins
  EXPECT_EQ(client_app::choose_followed(agents, 99, 20), 20u);    // keeps its target
  EXPECT_EQ(client_app::choose_followed(agents, none, 1), 1u);    // even a virtual one
  // Lowest tracked leader the camera sees, before a ghost with a lower id.
  EXPECT_EQ(client_app::choose_followed(agents, none, 77), 15u);
  agents.erase(agents.begin() + 1);
  agents.erase(agents.begin() + 2);  // only the ghost and the remote leader are left
  EXPECT_EQ(client_app::choose_followed(agents, none, none), 8u);
  agents.erase(agents.begin() + 1);
  EXPECT_EQ(client_app::choose_followed(agents, none, none), 30u);
  EXPECT_EQ(client_app::choose_followed({}, none, none), none);
  const std::vector<RenderAgent> crowd{agent(1, kVirtual), agent(2, kVirtual)};
  EXPECT_EQ(client_app::choose_followed(crowd, none, none), none);
}

TEST(ClientAppFrame, AViewportIsSentOnceItCullsSomething) {
  render::FloorPlan plan;
  plan.max_x = 40;
  plan.max_y = 20;
  const protocol::Viewport all{-2, -5, 42, 25}, part{5, 5, 15, 12};
  EXPECT_FALSE(client_app::viewport_worth_sending(all, &plan, false));     // fitted: culls nothing
  EXPECT_FALSE(client_app::viewport_worth_sending(part, nullptr, false));  // no scene yet
  EXPECT_TRUE(client_app::viewport_worth_sending(part, &plan, false));
  EXPECT_TRUE(client_app::viewport_worth_sending(all, &plan, true));  // sent once: always
  const protocol::Viewport empty{5, 5, 5, 9}, nan{std::nanf(""), 0, 1, 1};
  EXPECT_FALSE(client_app::viewport_worth_sending(empty, &plan, true));
  EXPECT_FALSE(client_app::viewport_worth_sending(nan, &plan, true));
}

TEST(ClientAppFrame, StickIsClampedAndScaled) {
  auto in = client_app::to_client_input(1, 0);
  EXPECT_EQ(in.move_x, 32767);
  EXPECT_EQ(in.move_y, 0);
  in = client_app::to_client_input(0, -0.5f);
  EXPECT_EQ(in.move_y, -16384);
  in = client_app::to_client_input(1, 1);  // a diagonal key pair: full speed, not √2
  EXPECT_NEAR(std::hypot(in.move_x, in.move_y), 32767, 2);
  EXPECT_EQ(in.move_x, in.move_y);
  in = client_app::to_client_input(std::nanf(""), 1);
  EXPECT_EQ(in.move_x, 0);
  EXPECT_EQ(in.move_y, 0);
}

}  // namespace
