#pragma once
// Rectangles and areas of the floor (metres, y north).

#include "throng/sim/vec2.hpp"

namespace throng::sim {

struct Rect {
  Vec2 min{0, 0};
  Vec2 max{0, 0};
  [[nodiscard]] bool contains(Vec2 p) const {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y;
  }
  [[nodiscard]] float width() const { return max.x - min.x; }
  [[nodiscard]] float height() const { return max.y - min.y; }
  [[nodiscard]] float area() const { return width() * height(); }
};

// A goal or spawn area: a rectangle, or a circle when radius > 0.
struct Area {
  Rect rect;
  Vec2 center{0, 0};
  float radius = 0.0f;
  [[nodiscard]] bool is_circle() const { return radius > 0.0f; }
  [[nodiscard]] bool contains(Vec2 p) const {
    if (is_circle()) return dist2(p, center) <= radius * radius;
    return rect.contains(p);
  }
  [[nodiscard]] Rect bounds() const {
    if (is_circle())
      return {{center.x - radius, center.y - radius}, {center.x + radius, center.y + radius}};
    return rect;
  }
  [[nodiscard]] Area translated(Vec2 d) const {
    return Area{{rect.min + d, rect.max + d}, center + d, radius};
  }
  static Area make_rect(Vec2 lo, Vec2 hi) { return Area{{lo, hi}, {}, 0.0f}; }
  static Area make_circle(Vec2 c, float r) { return Area{{}, c, r}; }
};

}  // namespace throng::sim
