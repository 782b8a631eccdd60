#pragma once
// Small floor geometry for placing teammates and targets: inside the bounds, not through walls.
// O(walls) per query; used a few times per leader or visitor, never per agent and tick.

#include "throng/sim/scene.hpp"

namespace throng::game {

// p moved inside the bounds by at least `inset` metres.
[[nodiscard]] sim::Vec2 clamp_into(const sim::Rect& bounds, sim::Vec2 p, float inset);

// True when the straight move a -> b crosses no wall of the scene and b keeps at least
// `clearance` metres from every wall.
[[nodiscard]] bool reachable(const sim::SceneDesc& scene, sim::Vec2 a, sim::Vec2 b,
                             float clearance);

// The point of the area nearest to p (p itself when inside).
[[nodiscard]] sim::Vec2 nearest_point(const sim::Area& area, sim::Vec2 p);

[[nodiscard]] inline sim::Vec2 rotated(sim::Vec2 v, float c, float s) {
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

}  // namespace throng::game
