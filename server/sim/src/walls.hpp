#pragma once
// Static wall geometry: segments in structure-of-arrays form and the geometric predicates the
// force kernel, the integrator's crossing guard and the navigation fields share.

#include <cstdint>
#include <vector>

#include "throng/sim/scene.hpp"

namespace throng::sim {

struct WallArrays {
  std::vector<float> ax, ay, bx, by;
  [[nodiscard]] size_t size() const { return ax.size(); }
  void push(const WallSegment& w) {
    ax.push_back(w.a.x);
    ay.push_back(w.a.y);
    bx.push_back(w.b.x);
    by.push_back(w.b.y);
  }
};

// Closest point to p on segment ab.
inline Vec2 closest_on_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const float len2 = dot(ab, ab);
  float t = len2 > 0.0f ? dot(p - a, ab) / len2 : 0.0f;
  t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
  return a + t * ab;
}

// True when segments pq and ab intersect (proper crossing or touching).
bool segments_intersect(Vec2 p, Vec2 q, Vec2 a, Vec2 b);

// Squared distance between an axis-aligned rectangle and a segment.
float rect_segment_dist2(const Rect& r, Vec2 a, Vec2 b);

// Compressed lists: for each cell of a uniform grid, the walls within `reach` of the cell.
// open_border: the border cells reach to infinity outwards (for grids whose border cells hold
// everything outside, as the agent grid); otherwise walls away from the grid are left out.
struct CellLists {
  std::vector<uint32_t> start;  // size cells + 1
  std::vector<uint32_t> items;
  [[nodiscard]] const uint32_t* begin(size_t cell) const { return items.data() + start[cell]; }
  [[nodiscard]] const uint32_t* end(size_t cell) const { return items.data() + start[cell + 1]; }
};

CellLists build_wall_lists(const WallArrays& walls, Vec2 origin, float cell, uint32_t nx,
                           uint32_t ny, float reach, bool open_border);

}  // namespace throng::sim
