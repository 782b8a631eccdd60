#include "nav_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace throng::sim {

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

// Index k with (kDx[k], kDy[k]) == (dx, dy), for dx, dy in {-1, 0, 1}, not both 0.
int neighbour_index(int64_t dx, int64_t dy) {
  for (int k = 0; k < 8; ++k)
    if (kDx[k] == dx && kDy[k] == dy) return k;
  return 0;
}

// Unit vector of each direction code (0: none).
struct DirTable {
  Vec2 v[9];
  DirTable() : v{} {
    for (int k = 0; k < 8; ++k)
      v[k + 1] = normalized_or({static_cast<float>(kDx[k]), static_cast<float>(kDy[k])}, {0, 0});
  }
};
const DirTable kDirs;
// Paths closer than this to a wall cost up to (1 + kWallPenalty) times more per metre.
constexpr float kClearance = 0.8f;
constexpr float kWallPenalty = 2.0f;
}  // namespace

NavField NavField::build(const Rect& domain, float resolution, const Area& goal,
                         const WallArrays& walls) {
  NavField f;
  f.h_ = resolution;
  f.origin_ = domain.min;
  f.nx_ = std::max(1u, static_cast<uint32_t>(std::ceil(domain.width() / resolution)));
  f.ny_ = std::max(1u, static_cast<uint32_t>(std::ceil(domain.height() / resolution)));
  const size_t cells = size_t{f.nx_} * f.ny_;
  const float h = resolution;
  const auto center = [&](uint32_t cx, uint32_t cy) {
    return Vec2{f.origin_.x + (static_cast<float>(cx) + 0.5f) * h,
                f.origin_.y + (static_cast<float>(cy) + 0.5f) * h};
  };

  // Walls near each cell: those that a move to a neighbour could cross, and those that set
  // the cell's clearance.
  const CellLists near = build_wall_lists(walls, f.origin_, h, f.nx_, f.ny_,
                                          std::max(kClearance, 1.5f * h), /*open_border=*/false);
  std::vector<float> cost(cells, 1.0f);
  for (uint32_t cy = 0; cy < f.ny_; ++cy) {
    for (uint32_t cx = 0; cx < f.nx_; ++cx) {
      const size_t c = size_t{cy} * f.nx_ + cx;
      const Vec2 p = center(cx, cy);
      float clearance = kClearance;
      for (const uint32_t* w = near.begin(c); w != near.end(c); ++w) {
        const Vec2 a{walls.ax[*w], walls.ay[*w]}, b{walls.bx[*w], walls.by[*w]};
        clearance = std::min(clearance, std::sqrt(dist2(p, closest_on_segment(p, a, b))));
      }
      cost[c] = 1.0f + kWallPenalty * (1.0f - clearance / kClearance);
    }
  }
  const auto crosses_wall = [&](size_t c, Vec2 p, Vec2 q) {
    for (const uint32_t* w = near.begin(c); w != near.end(c); ++w) {
      if (segments_intersect(p, q, {walls.ax[*w], walls.ay[*w]}, {walls.bx[*w], walls.by[*w]}))
        return true;
    }
    return false;
  };

  f.dist_.assign(cells, kInf);
  using Entry = std::pair<float, uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  for (uint32_t cy = 0; cy < f.ny_; ++cy) {
    for (uint32_t cx = 0; cx < f.nx_; ++cx) {
      if (goal.contains(center(cx, cy))) {
        const uint32_t c = cy * f.nx_ + cx;
        f.dist_[c] = 0.0f;
        open.emplace(0.0f, c);
      }
    }
  }
  if (open.empty()) {  // a goal smaller than a cell: seed the cell holding its centre
    const Rect gb = goal.bounds();
    const Vec2 gc{(gb.min.x + gb.max.x) * 0.5f, (gb.min.y + gb.max.y) * 0.5f};
    const auto cx = static_cast<int64_t>(std::floor((gc.x - f.origin_.x) / h));
    const auto cy = static_cast<int64_t>(std::floor((gc.y - f.origin_.y) / h));
    if (cx >= 0 && cy >= 0 && cx < f.nx_ && cy < f.ny_) {
      const auto c = static_cast<uint32_t>(cy * f.nx_ + cx);
      f.dist_[c] = 0.0f;
      open.emplace(0.0f, c);
    }
  }
  while (!open.empty()) {
    const auto [d, c] = open.top();
    open.pop();
    if (d > f.dist_[c]) continue;
    const uint32_t cx = c % f.nx_, cy = c / f.nx_;
    const Vec2 p = center(cx, cy);
    for (int k = 0; k < 8; ++k) {
      const int64_t x = int64_t{cx} + kDx[k], y = int64_t{cy} + kDy[k];
      if (x < 0 || y < 0 || x >= f.nx_ || y >= f.ny_) continue;
      const auto n = static_cast<uint32_t>(y * f.nx_ + x);
      const Vec2 q = center(static_cast<uint32_t>(x), static_cast<uint32_t>(y));
      if (crosses_wall(c, p, q)) continue;
      const float len = k < 4 ? h : h * 1.41421356f;
      const float nd = d + len * 0.5f * (cost[c] + cost[n]);
      if (nd < f.dist_[n]) {
        f.dist_[n] = nd;
        open.emplace(nd, n);
      }
    }
  }

  // Direction of steepest descent to a neighbour reachable without crossing a wall.
  // Also which neighbours are open (reachable without crossing a wall), for direction().
  f.dir_.assign(cells, 0);
  f.open_.assign(cells, 0);
  for (uint32_t cy = 0; cy < f.ny_; ++cy) {
    for (uint32_t cx = 0; cx < f.nx_; ++cx) {
      const size_t c = size_t{cy} * f.nx_ + cx;
      const Vec2 p = center(cx, cy);
      for (int k = 0; k < 8; ++k) {
        const int64_t x = int64_t{cx} + kDx[k], y = int64_t{cy} + kDy[k];
        if (x < 0 || y < 0 || x >= f.nx_ || y >= f.ny_) continue;
        if (!crosses_wall(c, p, center(static_cast<uint32_t>(x), static_cast<uint32_t>(y))))
          f.open_[c] = static_cast<uint8_t>(f.open_[c] | (1u << k));
      }
      if (!(f.dist_[c] > 0.0f) || f.dist_[c] == kInf) continue;
      float best = 0.0f;
      uint8_t dir = 0;
      for (int k = 0; k < 8; ++k) {
        const int64_t x = int64_t{cx} + kDx[k], y = int64_t{cy} + kDy[k];
        if (x < 0 || y < 0 || x >= f.nx_ || y >= f.ny_) continue;
        const size_t n = static_cast<size_t>(y * f.nx_ + x);
        const float len = k < 4 ? 1.0f : 1.41421356f;
        const float slope = (f.dist_[c] - f.dist_[n]) / len;
        if (slope > best && (f.open_[c] & (1u << k))) {
          best = slope;
          dir = static_cast<uint8_t>(k + 1);
        }
      }
      f.dir_[c] = dir;
    }
  }
  return f;
}

Vec2 NavField::direction(Vec2 p) const {
  const float fx = (p.x - origin_.x) / h_ - 0.5f;
  const float fy = (p.y - origin_.y) / h_ - 0.5f;
  const float x0f = std::floor(fx), y0f = std::floor(fy);
  const float tx = fx - x0f, ty = fy - y0f;
  const auto x0 = static_cast<int64_t>(x0f), y0 = static_cast<int64_t>(y0f);
  // The cell holding p, and the 8-neighbour index of each offset from it.
  const int64_t hx = x0 + (tx >= 0.5f ? 1 : 0), hy = y0 + (ty >= 0.5f ? 1 : 0);
  if (hx < 0 || hy < 0 || hx >= nx_ || hy >= ny_) return {0, 0};
  const uint8_t open = open_[static_cast<size_t>(hy * nx_ + hx)];
  Vec2 sum{0, 0};
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      const int64_t x = x0 + i, y = y0 + j;
      if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
      // Blend only cells on p's side of any wall: a cell behind a wall points the way from
      // there, which from here is into the wall.
      const int64_t ox = x - hx, oy = y - hy;
      if ((ox != 0 || oy != 0) && !(open & (1u << neighbour_index(ox, oy)))) continue;
      const size_t c = static_cast<size_t>(y * nx_ + x);
      const float w = (i ? tx : 1.0f - tx) * (j ? ty : 1.0f - ty);
      const Vec2 d = kDirs.v[dir_[c]];
      sum.x += w * d.x;
      sum.y += w * d.y;
    }
  }
  return normalized_or(sum, {0, 0});
}

float NavField::distance(Vec2 p) const {
  const auto x = static_cast<int64_t>(std::floor((p.x - origin_.x) / h_));
  const auto y = static_cast<int64_t>(std::floor((p.y - origin_.y) / h_));
  if (x < 0 || y < 0 || x >= nx_ || y >= ny_) return kInf;
  return dist_[static_cast<size_t>(y * nx_ + x)];
}

}  // namespace throng::sim
