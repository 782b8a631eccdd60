#pragma once
// Navigation field of one goal: the walking distance to the goal area over a uniform grid,
// computed once per scene with Dijkstra (8-connected, moves that cross a wall forbidden, cells
// close to a wall made dearer so paths keep clear of them), and per cell the direction of
// steepest descent. Agents read a bilinear blend of the four nearest cells' directions, so
// they follow smooth paths around obstacles and through doors instead of walking into walls
// on the straight line to their goal.

#include <cstdint>
#include <vector>

#include "throng/sim/scene.hpp"
#include "walls.hpp"

namespace throng::sim {

class NavField {
public:
  static NavField build(const Rect& domain, float resolution, const Area& goal,
                        const WallArrays& walls);

  // Unit direction towards the goal at p; {0, 0} inside the goal, outside the domain or where
  // the goal cannot be reached (callers then steer straight at their target).
  [[nodiscard]] Vec2 direction(Vec2 p) const;
  // Walking distance to the goal from the cell containing p; +inf where unreachable.
  [[nodiscard]] float distance(Vec2 p) const;

  [[nodiscard]] uint32_t width() const { return nx_; }
  [[nodiscard]] uint32_t height() const { return ny_; }

private:
  Vec2 origin_{};
  float h_ = 1.0f;
  uint32_t nx_ = 0, ny_ = 0;
  std::vector<float> dist_;
  // Per cell, which neighbour is downhill: 0 none, k + 1 for neighbour k of the 8. One byte a
  // cell (not two floats): a tiled 250k-agent scene holds hundreds of fields, and agents in
  // a row of cells read many of them each tick.
  std::vector<uint8_t> dir_;
  std::vector<uint8_t> open_;  // per cell, bit k: neighbour k is reachable (no wall between)
};

}  // namespace throng::sim
