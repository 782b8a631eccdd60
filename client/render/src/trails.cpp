#include "trails.hpp"

#include <algorithm>
#include <cmath>

#include "palette.hpp"

namespace throng::render {

bool Trails::has_trail(const AgentInstance& a) {
  return a.kind == static_cast<uint8_t>(AgentKind::Tracked) ||
         a.kind == static_cast<uint8_t>(AgentKind::Remote) || (a.flags & kAgentPlayer) != 0;
}

void Trails::update(std::span<const AgentInstance> agents, double time_s) {
  if (time_s < last_time_) trails_.clear();
  last_time_ = time_s;
  for (const AgentInstance& a : agents) {
    if (!has_trail(a) || !std::isfinite(a.x) || !std::isfinite(a.y)) continue;
    auto it = trails_.find(a.id);
    if (it == trails_.end()) {
      if (trails_.size() >= kMaxTrails) continue;
      it = trails_.emplace(a.id, Trail{}).first;
    }
    Trail& t = it->second;
    t.seen = time_s;
    t.remote = a.kind == static_cast<uint8_t>(AgentKind::Remote) || (a.flags & kAgentPlayer);
    if (t.points.empty() || time_s - t.points.back().t >= kMinStep_s)
      t.points.push_back({a.x, a.y, time_s});
    else
      t.points.back() = {a.x, a.y, t.points.back().t};  // the head follows the agent
  }
  for (auto it = trails_.begin(); it != trails_.end();) {
    Trail& t = it->second;
    while (!t.points.empty() && time_s - t.points.front().t > seconds_) t.points.pop_front();
    if (t.seen != time_s || t.points.empty())
      it = trails_.erase(it);
    else
      ++it;
  }
}

void Trails::build(double time_s, float width_m, ShapeMesh& mesh) const {
  if (!(seconds_ > 0)) return;
  for (const auto& [id, t] : trails_) {
    const uint32_t rgb = t.remote ? palette::kTrailRemote : palette::kTrailTracked;
    for (std::size_t i = 1; i < t.points.size(); ++i) {
      const Point& a = t.points[i - 1];
      const Point& b = t.points[i];
      const double age = time_s - b.t;
      const float alpha = 0.75f * std::clamp(1.0f - static_cast<float>(age) / seconds_, 0.0f, 1.0f);
      mesh.line(a.x, a.y, b.x, b.y, width_m, rgba_of(rgb, alpha), false);
    }
  }
}

}  // namespace throng::render
