#include "interest.hpp"

#include <algorithm>
#include <memory>

namespace throng::net::detail {

namespace {

// The viewport in wire units (cm from the bounds' minimum), margin included.
struct CmBox {
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  [[nodiscard]] bool contains(const protocol::AgentState& a) const {
    const auto x = static_cast<float>(a.x), y = static_cast<float>(a.y);
    return x >= min_x && x <= max_x && y >= min_y && y <= max_y;
  }
};

CmBox to_cm(const protocol::Quantization& q, const protocol::Viewport& v) {
  const float s = 1.0f / protocol::kPositionQuantum;
  return {(v.min_x - kViewportMargin - q.min_x) * s, (v.min_y - kViewportMargin - q.min_y) * s,
          (v.max_x + kViewportMargin - q.min_x) * s, (v.max_y + kViewportMargin - q.min_y) * s};
}

const protocol::AgentState* find(const protocol::View& v, uint32_t id) {
  const auto it =
      std::lower_bound(v.agents.begin(), v.agents.end(), id,
                       [](const protocol::AgentState& a, uint32_t k) { return a.id < k; });
  return it != v.agents.end() && it->id == id ? &*it : nullptr;
}

}  // namespace

InterestResult Interest::build(const protocol::Quantization& q, const InterestRequest& r) {
  const auto& agents = r.frame->agents;
  // A plain flag, not std::optional: GCC 12 warns maybe-uninitialized through the latter.
  const bool has_box = r.viewport.has_value();
  const CmBox box = has_box ? to_cm(q, *r.viewport) : CmBox{};
  uint8_t own_team = 0;
  if (r.leader != protocol::kNoAgent) {
    if (const auto* l = find(*r.frame, r.leader)) own_team = l->team;
  }

  // Accumulators follow the frame's agents (both sorted by id): a merge keeps those still
  // present, starts new ones at zero, forgets the departed.
  next_.clear();
  next_.reserve(agents.size());
  candidates_.clear();
  size_t k = 0;
  for (size_t i = 0; i < agents.size(); ++i) {
    const auto& a = agents[i];
    while (k < acc_.size() && acc_[k].first < a.id) ++k;
    float acc = k < acc_.size() && acc_[k].first == a.id ? acc_[k].second : 0.0f;
    float p = kPriorityInside;
    if (a.id == r.leader || (own_team != 0 && a.team == own_team)) {
      p = kPriorityOwn;
    } else if (has_box && !box.contains(a)) {
      p = kPriorityOutside;
    }
    acc += p;
    next_.emplace_back(a.id, acc);
    if (acc >= 1.0f) candidates_.push_back(static_cast<uint32_t>(i));
  }
  if (candidates_.size() > r.max_fresh) {
    const auto by_priority = [&](uint32_t x, uint32_t y) {
      return next_[x].second > next_[y].second || (next_[x].second == next_[y].second && x < y);
    };
    std::nth_element(candidates_.begin(), candidates_.begin() + static_cast<long>(r.max_fresh),
                     candidates_.end(), by_priority);
    candidates_.resize(r.max_fresh);
  }
  fresh_.assign(agents.size(), 0);
  for (const uint32_t i : candidates_) {
    fresh_[i] = 1;
    next_[i].second = 0.0f;
  }
  acc_.swap(next_);

  InterestResult out;
  auto view = std::make_shared<protocol::View>();
  view->tick = r.frame->tick;
  view->agents.reserve(agents.size());
  size_t b = 0;
  const auto* base = r.baseline ? &r.baseline->agents : nullptr;
  for (size_t i = 0; i < agents.size(); ++i) {
    if (fresh_[i]) {
      view->agents.push_back(agents[i]);
      ++out.fresh;
      continue;
    }
    if (!base) continue;
    while (b < base->size() && (*base)[b].id < agents[i].id) ++b;
    if (b < base->size() && (*base)[b].id == agents[i].id) {
      view->agents.push_back((*base)[b]);  // held: what the client already has
      ++out.held;
    }
  }
  out.view = std::move(view);
  return out;
}

}  // namespace throng::net::detail
