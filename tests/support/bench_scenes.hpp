#pragma once
// Scenes for benchmarks, shared by the simulation and protocol benchmarks.
//
// tiled_plaza(n): content/scenes/plaza.json tiled k×k (k = ceil(sqrt(n / plaza agents))) with
// its spawners scaled so the world holds exactly n agents at the plaza's own density. Each
// tile keeps its walls, goals (navigation fields bounded to the tile) and plans.
// Needs THRONG_SOURCE_DIR (the benchmark targets define it).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "throng/scene/scene_loader.hpp"
#include "throng/sim/scene.hpp"

namespace throng::test {

inline sim::SceneDesc tiled_plaza(int64_t n) {
  using namespace throng::sim;
  auto loaded =
      throng::scene::load_scene_file(std::string(THRONG_SOURCE_DIR) + "/content/scenes/plaza.json");
  if (!loaded) {
    std::fprintf(stderr, "plaza: %s\n", loaded.error().message.c_str());
    std::abort();
  }
  const SceneDesc& tile = *loaded;
  uint64_t per_tile = 0;
  for (const auto& sp : tile.spawners) per_tile += sp.initial;
  const auto k = static_cast<int>(
      std::ceil(std::sqrt(static_cast<double>(n) / static_cast<double>(per_tile))));
  const float w = tile.bounds.width(), h = tile.bounds.height();
  const double scale = static_cast<double>(n) / (static_cast<double>(per_tile) * k * k);
  SceneDesc s = tile;
  s.name = "plaza-tiled";
  s.walls.clear();
  s.goals.clear();
  s.plans.clear();
  s.spawners.clear();
  s.bounds = {tile.bounds.min,
              {tile.bounds.min.x + w * static_cast<float>(k),
               tile.bounds.min.y + h * static_cast<float>(k)}};
  int64_t placed = 0;
  for (int ty = 0; ty < k; ++ty) {
    for (int tx = 0; tx < k; ++tx) {
      const Vec2 off{w * static_cast<float>(tx), h * static_cast<float>(ty)};
      const auto goal0 = static_cast<uint32_t>(s.goals.size());
      const auto plan0 = static_cast<uint32_t>(s.plans.size());
      for (const auto& wall : tile.walls) s.walls.push_back({wall.a + off, wall.b + off});
      for (GoalDesc g : tile.goals) {
        g.area = g.area.translated(off);
        g.field_bounds = Rect{tile.bounds.min + off, tile.bounds.max + off};  // this tile only
        s.goals.push_back(g);
      }
      for (PlanDesc p : tile.plans) {
        for (auto& gi : p.goals) gi += goal0;
        s.plans.push_back(p);
      }
      for (SpawnerDesc sp : tile.spawners) {
        sp.area = sp.area.translated(off);
        sp.plan += plan0;
        sp.initial = static_cast<uint32_t>(std::floor(sp.initial * scale));
        placed += sp.initial;
        s.spawners.push_back(sp);
      }
    }
  }
  // Rounding: put the difference on the last spawner so the world holds exactly n agents.
  s.spawners.back().initial =
      static_cast<uint32_t>(static_cast<int64_t>(s.spawners.back().initial) + n - placed);
  return s;
}

}  // namespace throng::test
