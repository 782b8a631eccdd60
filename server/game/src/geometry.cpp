#include "geometry.hpp"

#include <algorithm>
#include <cmath>

namespace throng::game {

using sim::Vec2;

Vec2 clamp_into(const sim::Rect& b, Vec2 p, float inset) {
  const float ix = std::min(inset, 0.5f * b.width()), iy = std::min(inset, 0.5f * b.height());
  return {std::clamp(p.x, b.min.x + ix, b.max.x - ix), std::clamp(p.y, b.min.y + iy, b.max.y - iy)};
}

namespace {

// Proper or touching intersection of segments ab and cd.
bool segments_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const Vec2 r = b - a, s = d - c;
  const float den = sim::cross(r, s);
  const Vec2 ac = c - a;
  if (std::fabs(den) < 1e-12f) return false;  // parallel: the clearance test catches grazing
  const float t = sim::cross(ac, s) / den, u = sim::cross(ac, r) / den;
  return t >= 0.0f && t <= 1.0f && u >= 0.0f && u <= 1.0f;
}

float point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const float l2 = sim::dot(ab, ab);
  const float t = l2 > 0.0f ? std::clamp(sim::dot(p - a, ab) / l2, 0.0f, 1.0f) : 0.0f;
  return sim::length(p - (a + t * ab));
}

}  // namespace

bool reachable(const sim::SceneDesc& scene, Vec2 a, Vec2 b, float clearance) {
  if (!scene.bounds.contains(b)) return false;
  for (const sim::WallSegment& w : scene.walls) {
    if (segments_cross(a, b, w.a, w.b)) return false;
    if (point_segment_distance(b, w.a, w.b) < clearance) return false;
  }
  return true;
}

Vec2 nearest_point(const sim::Area& area, Vec2 p) {
  if (area.contains(p)) return p;
  if (area.is_circle()) {
    const Vec2 d = sim::normalized_or(p - area.center, {1, 0});
    return area.center + area.radius * d;
  }
  return {std::clamp(p.x, area.rect.min.x, area.rect.max.x),
          std::clamp(p.y, area.rect.min.y, area.rect.max.y)};
}

}  // namespace throng::game
