#pragma once
// Small builders for scenes made in test code, so each test states only what it is about.

#include <string>
#include <utility>
#include <vector>

#include "throng/sim/scene.hpp"

namespace throng::test {

using sim::Area;
using sim::GroupSizes;
using sim::PlanDesc;
using sim::PlanEnd;
using sim::PlanOrder;
using sim::Rect;
using sim::SceneDesc;
using sim::SpawnerDesc;
using sim::Vec2;

// The four walls of the rectangle [lo, hi].
inline void add_box_walls(SceneDesc& s, Vec2 lo, Vec2 hi) {
  const Vec2 c[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
  for (int i = 0; i < 4; ++i) s.walls.push_back({c[i], c[(i + 1) % 4]});
}

// A scene of the given bounds, enclosed by walls along them.
inline SceneDesc walled_scene(std::string name, Rect bounds) {
  SceneDesc s;
  s.name = std::move(name);
  s.bounds = bounds;
  add_box_walls(s, bounds.min, bounds.max);
  return s;
}

inline PlanDesc make_plan(std::string name, std::vector<uint32_t> goals,
                          PlanOrder order = PlanOrder::Sequence, PlanEnd end = PlanEnd::Loop) {
  PlanDesc p;
  p.name = std::move(name);
  p.goals = std::move(goals);
  p.order = order;
  p.end = end;
  return p;
}

inline SpawnerDesc make_spawner(std::string name, Area area, uint32_t initial,
                                GroupSizes groups = {}, uint32_t plan = 0) {
  SpawnerDesc sp;
  sp.name = std::move(name);
  sp.area = area;
  sp.initial = initial;
  sp.groups = std::move(groups);
  sp.plan = plan;
  return sp;
}

}  // namespace throng::test
