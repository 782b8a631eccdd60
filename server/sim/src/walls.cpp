#include "walls.hpp"

#include <algorithm>
#include <cmath>

namespace throng::sim {

namespace {
float orient(Vec2 a, Vec2 b, Vec2 c) {
  return cross(b - a, c - a);
}
bool on_segment(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}
float point_rect_dist2(Vec2 p, const Rect& r) {
  const float dx = std::max({r.min.x - p.x, 0.0f, p.x - r.max.x});
  const float dy = std::max({r.min.y - p.y, 0.0f, p.y - r.max.y});
  return dx * dx + dy * dy;
}
}  // namespace

bool segments_intersect(Vec2 p, Vec2 q, Vec2 a, Vec2 b) {
  const float d1 = orient(a, b, p), d2 = orient(a, b, q);
  const float d3 = orient(p, q, a), d4 = orient(p, q, b);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  if (d1 == 0 && on_segment(a, b, p)) return true;
  if (d2 == 0 && on_segment(a, b, q)) return true;
  if (d3 == 0 && on_segment(p, q, a)) return true;
  if (d4 == 0 && on_segment(p, q, b)) return true;
  return false;
}

float rect_segment_dist2(const Rect& r, Vec2 a, Vec2 b) {
  if (r.contains(a) || r.contains(b)) return 0.0f;
  const Vec2 c[4] = {r.min, {r.max.x, r.min.y}, r.max, {r.min.x, r.max.y}};
  for (int i = 0; i < 4; ++i)
    if (segments_intersect(a, b, c[i], c[(i + 1) % 4])) return 0.0f;
  float best = std::min(point_rect_dist2(a, r), point_rect_dist2(b, r));
  for (const Vec2& corner : c)
    best = std::min(best, dist2(corner, closest_on_segment(corner, a, b)));
  return best;
}

CellLists build_wall_lists(const WallArrays& walls, Vec2 origin, float cell, uint32_t nx,
                           uint32_t ny, float reach, bool open_border) {
  const size_t cells = size_t{nx} * ny;
  std::vector<std::vector<uint32_t>> per_cell(cells);
  const float reach2 = reach * reach;
  for (uint32_t w = 0; w < walls.size(); ++w) {
    const Vec2 a{walls.ax[w], walls.ay[w]}, b{walls.bx[w], walls.by[w]};
    const Rect grid{
        origin,
        {origin.x + cell * static_cast<float>(nx), origin.y + cell * static_cast<float>(ny)}};
    if (!open_border && rect_segment_dist2(grid, a, b) > reach * reach) continue;  // elsewhere
    // Only cells inside the segment's bounding box grown by reach can be within reach.
    const auto to_cell = [&](float v, float o, uint32_t n) {
      const float c = std::floor((v - o) / cell);
      return static_cast<uint32_t>(std::clamp(c, 0.0f, static_cast<float>(n - 1)));
    };
    const uint32_t x0 = to_cell(std::min(a.x, b.x) - reach, origin.x, nx);
    const uint32_t x1 = to_cell(std::max(a.x, b.x) + reach, origin.x, nx);
    const uint32_t y0 = to_cell(std::min(a.y, b.y) - reach, origin.y, ny);
    const uint32_t y1 = to_cell(std::max(a.y, b.y) + reach, origin.y, ny);
    for (uint32_t cy = y0; cy <= y1; ++cy) {
      for (uint32_t cx = x0; cx <= x1; ++cx) {
        // With an open border, border cells also hold agents clamped from outside the grid:
        // they extend to infinity outwards so such agents still see the walls.
        Rect r{{origin.x + static_cast<float>(cx) * cell, origin.y + static_cast<float>(cy) * cell},
               {origin.x + static_cast<float>(cx + 1) * cell,
                origin.y + static_cast<float>(cy + 1) * cell}};
        if (open_border) {
          if (cx == 0) r.min.x = -1e6f;
          if (cy == 0) r.min.y = -1e6f;
          if (cx == nx - 1) r.max.x = 1e6f;
          if (cy == ny - 1) r.max.y = 1e6f;
        }
        if (rect_segment_dist2(r, a, b) <= reach2) per_cell[size_t{cy} * nx + cx].push_back(w);
      }
    }
  }
  CellLists lists;
  lists.start.resize(cells + 1, 0);
  for (size_t c = 0; c < cells; ++c)
    lists.start[c + 1] = lists.start[c] + static_cast<uint32_t>(per_cell[c].size());
  lists.items.reserve(lists.start[cells]);
  for (const auto& v : per_cell) lists.items.insert(lists.items.end(), v.begin(), v.end());
  return lists;
}

}  // namespace throng::sim
