#pragma once
// 2D vector for APIs and cold code. Hot loops work on separate x/y arrays instead.

#include <cmath>

namespace throng::sim {

struct Vec2 {
  float x = 0.0f;
  float y = 0.0f;
};

inline Vec2 operator+(Vec2 a, Vec2 b) {
  return {a.x + b.x, a.y + b.y};
}
inline Vec2 operator-(Vec2 a, Vec2 b) {
  return {a.x - b.x, a.y - b.y};
}
inline Vec2 operator*(float s, Vec2 a) {
  return {s * a.x, s * a.y};
}
inline float dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
inline float cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
inline float length(Vec2 a) {
  return std::sqrt(dot(a, a));
}
inline float dist2(Vec2 a, Vec2 b) {
  return dot(a - b, a - b);
}
inline bool is_finite(Vec2 a) {
  return std::isfinite(a.x) && std::isfinite(a.y);
}
inline Vec2 normalized_or(Vec2 a, Vec2 fallback) {
  const float l = length(a);
  return l > 1e-9f ? Vec2{a.x / l, a.y / l} : fallback;
}

}  // namespace throng::sim
