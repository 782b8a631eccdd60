#include "agent_grid.hpp"

#include <algorithm>
#include <cmath>

namespace throng::game {

void AgentGrid::clear() {
  entries_.clear();
  start_.clear();
  built_ = false;
  world_ = nullptr;
}

int64_t AgentGrid::cell_x(float x) const {
  return std::clamp<int64_t>(static_cast<int64_t>(std::floor((x - origin_.x) / cell_)), 0, nx_ - 1);
}
int64_t AgentGrid::cell_y(float y) const {
  return std::clamp<int64_t>(static_cast<int64_t>(std::floor((y - origin_.y) / cell_)), 0, ny_ - 1);
}

void AgentGrid::build(const sim::World& world, float cell,
                      const std::function<bool(size_t)>& keep) {
  const sim::Rect& b = world.scene().bounds;
  origin_ = b.min;
  cell_ = std::max(cell, 0.5f);
  const auto cells = [&] {
    return std::max<int64_t>(1, static_cast<int64_t>(std::ceil(b.width() / cell_))) *
           std::max<int64_t>(1, static_cast<int64_t>(std::ceil(b.height() / cell_)));
  };
  while (cells() > 65536) cell_ *= 2.0f;
  nx_ = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(b.width() / cell_)));
  ny_ = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(b.height() / cell_)));

  const size_t n = world.size();
  const auto px = world.pos_x(), py = world.pos_y();
  const auto groups = world.groups();
  std::vector<uint32_t> kept;
  std::vector<uint32_t> cell_of;
  kept.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (!keep(i)) continue;
    kept.push_back(static_cast<uint32_t>(i));
    cell_of.push_back(static_cast<uint32_t>(cell_y(py[i]) * nx_ + cell_x(px[i])));
  }
  // Counting sort by cell, stable: dense order within a cell.
  start_.assign(static_cast<size_t>(nx_ * ny_) + 1, 0);
  for (const uint32_t c : cell_of) ++start_[c + 1];
  for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  entries_.resize(kept.size());
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (size_t k = 0; k < kept.size(); ++k) {
    const uint32_t i = kept[k];
    entries_[fill[cell_of[k]]++] = {world.id_at(i), {px[i], py[i]}, groups[i]};
  }
  built_ = true;
  world_ = &world;
  tick_ = world.tick();
  spawned_ = world.stats().spawned;
}

void AgentGrid::query(sim::Vec2 p, float radius, std::vector<Hit>& out) const {
  out.clear();
  if (!built_ || entries_.empty() || !(radius > 0.0f)) return;
  const float r2 = radius * radius;
  const int64_t x0 = cell_x(p.x - radius), x1 = cell_x(p.x + radius);
  const int64_t y0 = cell_y(p.y - radius), y1 = cell_y(p.y + radius);
  for (int64_t y = y0; y <= y1; ++y) {
    const auto row = static_cast<size_t>(y * nx_);
    for (uint32_t k = start_[row + static_cast<size_t>(x0)];
         k < start_[row + static_cast<size_t>(x1) + 1]; ++k) {
      const float d2 = sim::dist2(entries_[k].position, p);
      if (d2 <= r2) out.push_back({d2, k});
    }
  }
  std::sort(out.begin(), out.end(), [&](const Hit& a, const Hit& b) {
    if (a.d2 != b.d2) return a.d2 < b.d2;
    return entries_[a.entry].id.slot < entries_[b.entry].id.slot;
  });
}

}  // namespace throng::game
