// The scene as the Welcome describes it, and the quantization its bounds and tick rate fix.

#include <algorithm>
#include <cmath>

#include "throng/net/world_bridge.hpp"

namespace throng::net {

protocol::SceneInfo describe_scene(const sim::SceneDesc& scene) {
  protocol::SceneInfo info;
  info.name = scene.name;
  info.min_x = scene.bounds.min.x;
  info.min_y = scene.bounds.min.y;
  info.max_x = scene.bounds.max.x;
  info.max_y = scene.bounds.max.y;
  for (const auto& w : scene.walls) info.walls.push_back({w.a.x, w.a.y, w.b.x, w.b.y});
  // Goals are the scene's named zones (where crowds go); their bounding boxes suffice for
  // drawing and for choosing a viewport.
  for (const auto& g : scene.goals) {
    const sim::Rect r = g.area.bounds();
    info.zones.push_back({g.name, r.min.x, r.min.y, r.max.x, r.max.y});
  }
  // Teams and capture zones are the game's: the director adds them (Director::scene_info).
  return info;
}

protocol::Quantization quantization_for(const sim::SceneDesc& scene) {
  protocol::Quantization q;
  q.min_x = scene.bounds.min.x;
  q.min_y = scene.bounds.min.y;
  q.max_x = scene.bounds.max.x;
  q.max_y = scene.bounds.max.y;
  const double rate = scene.sim.dt > 0 ? std::round(1.0 / scene.sim.dt) : 0.0;
  q.tick_rate = static_cast<uint16_t>(std::clamp(rate, 0.0, 65535.0));  // 0: valid() says no
  return q;
}

}  // namespace throng::net
