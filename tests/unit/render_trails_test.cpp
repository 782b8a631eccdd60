// Trail history (no GL): who gets a trail, how long it is, when it goes.

#include <gtest/gtest.h>

#include "trails.hpp"

namespace throng::render {
namespace {

AgentInstance at(uint32_t id, float x, AgentKind kind, uint8_t flags = 0) {
  AgentInstance a;
  a.id = id;
  a.x = x;
  a.kind = static_cast<uint8_t>(kind);
  a.flags = flags;
  return a;
}

TEST(RenderTrails, TrackedPeopleAndPlayersOnly) {
  Trails trails(2.0f);
  const std::vector<AgentInstance> agents = {
      at(1, 0, AgentKind::Tracked), at(2, 0, AgentKind::Virtual), at(3, 0, AgentKind::Remote),
      at(4, 0, AgentKind::Virtual, kAgentPlayer), at(5, 0, AgentKind::Tracked, kAgentGhost)};
  trails.update(agents, 0.0);
  EXPECT_EQ(trails.size(), 4u);  // all but the virtual agent
}

TEST(RenderTrails, OldPointsFadeOutAndGoneAgentsLoseTheirTrail) {
  Trails trails(1.0f);
  ShapeMesh mesh;
  for (int i = 0; i <= 60; ++i) {  // 2 s at 30 Hz, walking +x at 1 m/s
    const double t = i / 30.0;
    trails.update(std::vector{at(1, static_cast<float>(t), AgentKind::Tracked)}, t);
  }
  mesh.clear();
  trails.build(2.0, 0.1f, mesh);
  // About 1 s of 30 Hz points: ~30 segments of 6 vertices.
  const std::size_t segments = mesh.vertices().size() / 6;
  EXPECT_GE(segments, 28u);
  EXPECT_LE(segments, 31u);
  // No point older than the trail: every vertex within ~1 m behind the head (x = 2).
  for (const ShapeVertex& v : mesh.vertices()) EXPECT_GT(v.x, 0.9f);
  // The newest segment is the most opaque.
  const uint32_t first_alpha = mesh.vertices().front().rgba >> 24;
  uint32_t max_alpha = 0;
  for (const ShapeVertex& v : mesh.vertices()) max_alpha = std::max(max_alpha, v.rgba >> 24);
  EXPECT_GT(max_alpha, first_alpha);
  // The agent leaves: its trail goes.
  trails.update(std::vector{at(2, 0, AgentKind::Tracked)}, 2.1);
  mesh.clear();
  trails.build(2.1, 0.1f, mesh);
  EXPECT_EQ(trails.size(), 1u);
  EXPECT_TRUE(mesh.vertices().empty());  // the new one has a single point: no segment yet
}

TEST(RenderTrails, TimeGoingBackStartsOver) {
  Trails trails(2.0f);
  trails.update(std::vector{at(1, 0, AgentKind::Tracked)}, 5.0);
  trails.update(std::vector{at(1, 1, AgentKind::Tracked)}, 5.5);
  trails.update(std::vector{at(1, 2, AgentKind::Tracked)}, 1.0);
  ShapeMesh mesh;
  trails.build(1.0, 0.1f, mesh);
  EXPECT_TRUE(mesh.vertices().empty());
  EXPECT_EQ(trails.size(), 1u);
}

TEST(RenderTrails, CappedNumberOfTrails) {
  Trails trails(2.0f);
  std::vector<AgentInstance> many;
  for (uint32_t i = 0; i < Trails::kMaxTrails + 100; ++i)
    many.push_back(at(i, 0, AgentKind::Tracked));
  trails.update(many, 0.0);
  EXPECT_EQ(trails.size(), Trails::kMaxTrails);
}

}  // namespace
}  // namespace throng::render
