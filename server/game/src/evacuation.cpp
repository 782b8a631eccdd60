#include "throng/game/evacuation.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

#include "geometry.hpp"

namespace throng::game {

EvacuationRules::EvacuationRules(const sim::EvacuationDesc& desc) : desc_(desc) {}

uint64_t EvacuationRules::total() const {
  return std::accumulate(totals_.begin(), totals_.end(), uint64_t{0});
}

void EvacuationRules::count(const sim::World& world) {
  const auto& by_goal = world.stats().arrived_by_goal;
  for (size_t k = 0; k < desc_.exits.size(); ++k) {
    const uint32_t g = desc_.exits[k];
    const uint64_t now = g < by_goal.size() ? by_goal[g] : 0;
    totals_[k] = now - base_[k];
  }
}

void EvacuationRules::enter(sim::World& world, Teams&, std::vector<GameEvent>&) {
  const size_t n = desc_.exits.size();
  base_.assign(n, 0);
  const auto& by_goal = world.stats().arrived_by_goal;
  for (size_t k = 0; k < n; ++k) {
    if (desc_.exits[k] < by_goal.size()) base_[k] = by_goal[desc_.exits[k]];
  }
  totals_.assign(n, 0);
  at_report_.assign(n, 0);
  rates_.assign(n, 0.0f);
  last_report_ = world.time();
  sent_.clear();
  send_groups(world);
}

void EvacuationRules::send_groups(sim::World& world) {
  const sim::SceneDesc& scene = world.scene();
  if (desc_.exits.empty()) return;
  const size_t n = world.size();
  const auto px = world.pos_x(), py = world.pos_y();
  const auto groups = world.groups();
  // One pass over the agents; each group is decided by its first member in dense order.
  const auto stamp = static_cast<uint32_t>(world.tick() + 1);
  std::vector<std::pair<sim::GroupId, uint32_t>> todo;  // group, exit plan
  for (size_t i = 0; i < n; ++i) {
    const sim::GroupId g = groups[i];
    if (g >= seen_tick_.size()) seen_tick_.resize(g + 1, 0);
    if (seen_tick_[g] == stamp) continue;
    seen_tick_[g] = stamp;
    const auto plan = world.group_plan(g);
    if (!plan) continue;
    if (const auto it = sent_.find(g); it != sent_.end() && it->second.exit_plan == *plan) continue;
    if (std::find(desc_.exit_plans.begin(), desc_.exit_plans.end(), *plan) !=
        desc_.exit_plans.end())
      continue;                           // already heading out (the scene put it there)
    if (world.group_leader(g)) continue;  // a team: it follows its leader
    if (world.kinds()[i] != sim::AgentKind::Virtual) continue;  // a person or a player
    const sim::Vec2 p{px[i], py[i]};
    size_t best = 0;
    float best_d = std::numeric_limits<float>::infinity();
    for (size_t k = 0; k < desc_.exits.size(); ++k) {
      const sim::Area& area = scene.goals[desc_.exits[k]].area;
      const float d = sim::dist2(nearest_point(area, p), p);
      if (d < best_d) best = k, best_d = d;
    }
    todo.emplace_back(g, desc_.exit_plans[best]);
  }
  for (const auto& [g, exit_plan] : todo) {
    const uint32_t old = world.group_plan(g).value_or(sim::kNoPlan);
    if (!world.set_group_plan(g, exit_plan).ok()) continue;
    // A group id seen again after its group died is a new group: its plan now is its own.
    sent_[g] = Sent{old, exit_plan};
  }
}

void EvacuationRules::update(sim::World& world, Teams&, std::span<const Visitor>,
                             std::vector<GameEvent>& out) {
  send_groups(world);
  count(world);
  const double now = world.time();
  const double elapsed = now - last_report_;
  if (elapsed + 1e-9 < desc_.report_interval_s) return;
  const sim::SceneDesc& scene = world.scene();
  for (size_t k = 0; k < desc_.exits.size(); ++k) {
    rates_[k] = static_cast<float>(static_cast<double>(totals_[k] - at_report_[k]) / elapsed);
    at_report_[k] = totals_[k];
    out.push_back({GameEvent::Kind::ExitFlow, 0,
                   static_cast<int32_t>(std::min<uint64_t>(totals_[k], INT32_MAX)),
                   scene.goals[desc_.exits[k]].name, rates_[k]});
  }
  last_report_ = now;
}

void EvacuationRules::leave(sim::World& world, Teams&, std::vector<GameEvent>&) {
  const uint32_t first = world.scene().plans.empty() ? sim::kNoPlan : 0;
  for (const auto& [g, s] : sent_) {
    if (world.group_plan(g) != s.exit_plan) continue;  // gone, or re-planned by someone else
    const bool old_is_exit = std::find(desc_.exit_plans.begin(), desc_.exit_plans.end(),
                                       s.old_plan) != desc_.exit_plans.end();
    world.set_group_plan(g, old_is_exit ? first : s.old_plan);
  }
  sent_.clear();
}

}  // namespace throng::game
