#pragma once
// Shared pieces of the game tests: small walled scenes, a world stepped on one thread, and the
// per-tick drive the director does (Teams::update, Modes::update, World::step).

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <vector>

#include "support/scene_builder.hpp"
#include "throng/game/modes.hpp"
#include "throng/game/teams.hpp"
#include "throng/sim/world.hpp"

namespace throng::test {

using game::GameEvent;
using game::Modes;
using game::Teams;
using game::Visitor;
using sim::AgentId;
using sim::AgentKind;
using sim::World;

// A walled w × h room with one goal "middle" (a disc at the centre) and a looping plan
// "wander" to it (plan 0), no spawners.
inline sim::SceneDesc room(float w, float h) {
  sim::SceneDesc s = walled_scene("room", {{0, 0}, {w, h}});
  s.goals.push_back({"middle", sim::Area::make_circle({0.5f * w, 0.5f * h}, 1.0f), {}});
  s.plans.push_back(make_plan("wander", {0}));
  return s;
}

// A room whose crowd wanders between four corner goals at random (plan 0), `n` agents
// placed by a spawner over the whole floor, in groups of one and two.
inline sim::SceneDesc plaza(float w, float h, uint32_t n) {
  sim::SceneDesc s = walled_scene("plaza", {{0, 0}, {w, h}});
  const float m = 2.5f;
  s.goals.push_back({"sw", sim::Area::make_circle({m, m}, 1.5f), {}});
  s.goals.push_back({"se", sim::Area::make_circle({w - m, m}, 1.5f), {}});
  s.goals.push_back({"ne", sim::Area::make_circle({w - m, h - m}, 1.5f), {}});
  s.goals.push_back({"nw", sim::Area::make_circle({m, h - m}, 1.5f), {}});
  s.plans.push_back(make_plan("roam", {0, 1, 2, 3}, sim::PlanOrder::Random));
  sim::GroupSizes groups;
  groups.sizes = {1, 2};
  groups.weights = {0.6f, 0.4f};
  s.spawners.push_back(
      make_spawner("floor", sim::Area::make_rect({1, 1}, {w - 1, h - 1}), n, groups, 0));
  return s;
}

inline World make_world(const sim::SceneDesc& s) {
  auto w = World::create(s, sim::WorldOptions{1});
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  return std::move(*w);
}

inline AgentId spawn_virtual(World& w, sim::Vec2 at, uint32_t plan = 0) {
  sim::AgentSpawn s;
  s.position = at;
  s.plan = plan;
  auto id = w.spawn(s);
  EXPECT_TRUE(id.ok());
  return *id;
}

inline AgentId spawn_external(World& w, sim::Vec2 at, AgentKind kind = AgentKind::Tracked) {
  sim::AgentSpawn s;
  s.position = at;
  s.kind = kind;
  auto id = w.spawn(s);
  EXPECT_TRUE(id.ok());
  return *id;
}

// A person or player walking a scripted path: towards each waypoint in turn at `speed`,
// standing at the last one. Moved by set_external_state, as fusion and players do.
struct Walker {
  AgentId agent;
  sim::Vec2 position;
  std::vector<sim::Vec2> waypoints;
  float speed = 1.2f;
  size_t next = 0;
  sim::Vec2 velocity{0, 0};

  void advance(World& w) {
    const float dt = static_cast<float>(w.scene().sim.dt);
    velocity = {0, 0};
    while (next < waypoints.size()) {
      const sim::Vec2 to = waypoints[next] - position;
      const float d = sim::length(to);
      if (d < 1e-3f) {
        ++next;
        continue;
      }
      const float step = std::min(d, speed * dt);
      velocity = (speed / d) * to;
      position = position + (step / d) * to;
      break;
    }
    EXPECT_TRUE(w.set_external_state(agent, position, velocity).ok());
  }
  [[nodiscard]] Visitor visitor() const { return {agent, position, velocity, false}; }
};

// One tick as the director drives it: walkers, Teams::update, Modes::update, World::step.
inline std::vector<GameEvent> tick(World& w, Teams& teams, Modes* modes,
                                   std::vector<Walker*> walkers = {}) {
  std::vector<Visitor> visitors;
  for (Walker* k : walkers) {
    k->advance(w);
    visitors.push_back(k->visitor());
  }
  teams.update(w);
  std::vector<GameEvent> events;
  if (modes) events = modes->update(w, teams, visitors);
  w.step();
  return events;
}

inline uint64_t ticks_for(const World& w, double seconds) {
  return static_cast<uint64_t>(std::llround(seconds / w.scene().sim.dt));
}

}  // namespace throng::test
