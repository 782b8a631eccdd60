#include "throng/game/installation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "agent_grid.hpp"
#include "geometry.hpp"

namespace throng::game {

namespace {

using sim::AgentId;
using sim::GroupId;
using sim::Vec2;
using sim::World;

constexpr float kEvadeMargin = 1.0f;   // m beyond evade_radius that an evading group steps to
constexpr float kBoundsInset = 0.4f;   // m: targets stay this far inside the bounds
constexpr float kClearance = 0.3f;     // m: ... and this far from walls
constexpr float kRingSpacing = 0.7f;   // m of ring per gatherer (shoulder to shoulder)
constexpr double kGatherRetry = 0.5;   // s between looks for more gatherers
constexpr double kEvadeHoldMin = 0.8;  // s before an evading group is rechecked

std::vector<Visitor> sorted(std::span<const Visitor> visitors) {
  std::vector<Visitor> v(visitors.begin(), visitors.end());
  std::sort(v.begin(), v.end(),
            [](const Visitor& a, const Visitor& b) { return a.agent.packed() < b.agent.packed(); });
  return v;
}

float angle_of(Vec2 d) {
  return std::atan2(d.y, d.x);
}

float angular_distance(float a, float b) {
  const float d = std::fabs(std::remainder(a - b, 2.0f * std::numbers::pi_v<float>));
  return d;
}

}  // namespace

InstallationRules::InstallationRules(const sim::InstallationDesc& desc)
    : desc_(desc), grid_(std::make_unique<AgentGrid>()) {}
InstallationRules::~InstallationRules() = default;

void InstallationRules::enter(World&, Teams&, std::vector<GameEvent>&) {}

size_t InstallationRules::gathered(AgentId visitor) const {
  const auto it = watches_.find(visitor.packed());
  return it == watches_.end() ? 0 : it->second.gatherers.size();
}

std::vector<AgentId> InstallationRules::gatherers(AgentId visitor) const {
  std::vector<AgentId> out;
  if (const auto it = watches_.find(visitor.packed()); it != watches_.end()) {
    for (const Gatherer& g : it->second.gatherers) out.push_back(g.agent);
  }
  return out;
}

void InstallationRules::build_grid(const World& world, const Teams& teams,
                                   std::span<const Visitor> visitors, float cell) {
  if (grid_->built_for(world)) return;
  // Visitors' agents are Tracked (not free) unless they are ghosts: those are excluded here.
  std::vector<uint64_t> ghosts;
  for (const Visitor& v : visitors) {
    if (v.ghost) ghosts.push_back(v.agent.packed());
  }
  grid_->build(world, cell, [&](size_t i) {
    if (!teams.is_free(world, i)) return false;
    const uint64_t key = world.id_at(i).packed();
    if (!ghosts.empty() && std::find(ghosts.begin(), ghosts.end(), key) != ghosts.end())
      return false;
    return !gathering_.contains(key);
  });
}

void InstallationRules::update(World& world, Teams& teams, std::span<const Visitor> visitors,
                               std::vector<GameEvent>&) {
  const std::vector<Visitor> v = sorted(visitors);
  if (desc_.reaction == sim::Reaction::Evade) {
    if (v.empty() && evading_.empty()) return;
    build_grid(world, teams, v, std::max(desc_.evade_radius, 1.0f));
    evade(world, v);
  } else {
    curious(world, teams, v);
  }
}

bool InstallationRules::send_away(World& world, GroupId group, Vec2 from, Vec2 visitor) {
  const sim::SceneDesc& scene = world.scene();
  const Vec2 away = sim::normalized_or(from - visitor, {1.0f, 0.0f});
  const float step =
      std::max(0.5f, desc_.evade_radius + kEvadeMargin - std::sqrt(sim::dist2(from, visitor)));
  // Straight away, else turned by 45 and 90 degrees either way (along a wall).
  constexpr float kTurns[5] = {0.0f, 0.7853982f, -0.7853982f, 1.5707964f, -1.5707964f};
  for (const float turn : kTurns) {
    const Vec2 dir = rotated(away, std::cos(turn), std::sin(turn));
    const Vec2 target = clamp_into(scene.bounds, from + step * dir, kBoundsInset);
    if (sim::dist2(target, visitor) <= sim::dist2(from, visitor)) continue;  // not away
    if (!reachable(scene, from, target, kClearance)) continue;
    return world.set_group_target(group, target).ok();
  }
  return false;
}

void InstallationRules::evade(World& world, std::span<const Visitor> visitors) {
  const double now = world.time();
  const float r2 = desc_.evade_radius * desc_.evade_radius;
  const auto nearest_visitor = [&](Vec2 p) -> const Visitor* {
    const Visitor* best = nullptr;
    float bd = r2;
    for (const Visitor& v : visitors) {
      const float d = sim::dist2(v.position, p);
      if (d <= bd) best = &v, bd = d;
    }
    return best;
  };
  const double hold = kEvadeHoldMin + (desc_.evade_radius + kEvadeMargin) / 1.3;
  // Groups sent earlier: recheck when their hold is over; back to their plan when clear.
  for (auto it = evading_.begin(); it != evading_.end();) {
    const GroupId g = it->first;
    Evading& e = it->second;
    const bool member_in = world.group_of(e.member) == g;
    // A group is still ours when the member we noted is in it, or (the member gone) when it
    // still stands on a point target without a leader, as we left it.
    const bool ours = member_in || (world.group_size(g) > 0 && !world.group_leader(g) &&
                                    world.group_plan(g) == sim::kNoPlan);
    if (!ours) {
      it = evading_.erase(it);
      continue;
    }
    if (now < e.until) {
      ++it;
      continue;
    }
    if (member_in) {
      const Vec2 p = *world.position(e.member);
      if (const Visitor* v = nearest_visitor(p); v && send_away(world, g, p, v->position)) {
        e.until = now + hold;
        ++it;
        continue;
      }
    }
    world.set_group_plan(g, e.plan);
    it = evading_.erase(it);
  }
  std::vector<AgentGrid::Hit> hits;
  for (const Visitor& v : visitors) {
    grid_->query(v.position, desc_.evade_radius, hits);
    for (const AgentGrid::Hit& h : hits) {
      const AgentGrid::Entry& e = grid_->entry(h.entry);
      if (evading_.contains(e.group) || world.group_of(e.id) != e.group) continue;
      const uint32_t plan = world.group_plan(e.group).value_or(sim::kNoPlan);
      if (send_away(world, e.group, e.position, v.position))
        evading_.emplace(e.group, Evading{e.id, plan, now + hold});
    }
  }
}

void InstallationRules::curious(World& world, Teams& teams, std::span<const Visitor> visitors) {
  const double now = world.time();
  std::vector<uint64_t> seen;
  for (const Visitor& v : visitors) {
    const uint64_t key = v.agent.packed();
    seen.push_back(key);
    Watch& w = watches_[key];
    w.position = v.position;
    // Gatherers lost since (despawned, recruited into a team, moved by someone else).
    std::erase_if(w.gatherers, [&](const Gatherer& g) {
      const bool lost = !world.alive(g.agent) || world.group_of(g.agent) != g.own ||
                        teams.team_of(g.agent).has_value();
      if (lost) gathering_.erase(g.agent.packed());
      return lost;
    });
    if (sim::length(v.velocity) < desc_.still_speed) {
      if (w.still_since < 0.0) w.still_since = now;
    } else {
      w.still_since = -1.0;
      for (Gatherer& g : w.gatherers) release(world, teams, g);
      w.gatherers.clear();
    }
    if (w.still_since >= 0.0 && now - w.still_since >= desc_.still_seconds &&
        w.gatherers.size() < desc_.curious_max && now >= w.next_try) {
      w.next_try = now + kGatherRetry;
      build_grid(world, teams, visitors, std::max(desc_.curious_radius, 1.0f));
      gather(world, w, *grid_);
    }
  }
  std::sort(seen.begin(), seen.end());
  for (auto it = watches_.begin(); it != watches_.end();) {
    if (std::binary_search(seen.begin(), seen.end(), it->first)) {
      ++it;
      continue;
    }
    for (Gatherer& g : it->second.gatherers) release(world, teams, g);
    it = watches_.erase(it);
  }
}

void InstallationRules::gather(World& world, Watch& w, const AgentGrid& grid) {
  const sim::SceneDesc& scene = world.scene();
  const float circumference = 2.0f * std::numbers::pi_v<float> * desc_.gather_distance;
  const uint32_t slots = std::max<uint32_t>(
      1, std::min<uint32_t>(desc_.curious_max,
                            static_cast<uint32_t>(std::floor(circumference / kRingSpacing))));
  // Which points of the ring can be stood on: inside, with no wall between them and the
  // visitor.
  std::vector<uint8_t> open(slots, 1);
  std::vector<Vec2> spot(slots);
  for (uint32_t k = 0; k < slots; ++k) {
    const float a =
        2.0f * std::numbers::pi_v<float> * static_cast<float>(k) / static_cast<float>(slots);
    spot[k] = w.position + desc_.gather_distance * Vec2{std::cos(a), std::sin(a)};
    open[k] = scene.bounds.contains(spot[k]) && reachable(scene, w.position, spot[k], kClearance);
  }
  for (const Gatherer& g : w.gatherers) open[g.slot] = 0;

  std::vector<AgentGrid::Hit> hits;
  grid.query(w.position, desc_.curious_radius, hits);
  for (const AgentGrid::Hit& h : hits) {
    if (w.gatherers.size() >= desc_.curious_max) break;
    const AgentGrid::Entry& e = grid.entry(h.entry);
    if (gathering_.contains(e.id.packed()) || world.group_of(e.id) != e.group) continue;
    const float a = angle_of(e.position - w.position);
    uint32_t best = slots;
    float best_d = 10.0f;
    for (uint32_t k = 0; k < slots; ++k) {
      if (!open[k]) continue;
      const float ka =
          2.0f * std::numbers::pi_v<float> * static_cast<float>(k) / static_cast<float>(slots);
      const float d = angular_distance(a, ka);
      if (d < best_d) best = k, best_d = d;
    }
    if (best == slots) break;  // the ring is full
    Gatherer g;
    g.agent = e.id;
    g.slot = best;
    g.plan = world.group_plan(e.group).value_or(sim::kNoPlan);
    if (world.group_size(e.group) <= 1) {
      g.own = e.group;
      g.home = sim::kNoGroup;
    } else {
      // A friend of the same group, to know the group when it is time to rejoin: among the
      // nearby agents first, else any agent of the grid.
      g.home = e.group;
      for (const AgentGrid::Hit& o : hits) {
        const AgentGrid::Entry& f = grid.entry(o.entry);
        if (f.group == e.group && !(f.id == e.id)) {
          g.home_member = f.id;
          break;
        }
      }
      if (!g.home_member.valid()) {
        for (uint32_t k = 0; k < grid.size(); ++k) {
          const AgentGrid::Entry& f = grid.entry(k);
          if (f.group == e.group && !(f.id == e.id)) {
            g.home_member = f.id;
            break;
          }
        }
      }
      auto own = world.leave_group(e.id, sim::kNoPlan);
      if (!own) continue;
      g.own = *own;
    }
    if (!world.set_group_target(g.own, spot[best]).ok()) continue;
    open[best] = 0;
    gathering_[e.id.packed()] = true;
    w.gatherers.push_back(g);
  }
}

void InstallationRules::release(World& world, const Teams& teams, Gatherer& g) {
  gathering_.erase(g.agent.packed());
  if (!world.alive(g.agent) || world.group_of(g.agent) != g.own || teams.team_of(g.agent)) return;
  if (g.home != sim::kNoGroup) {
    const bool home_ok = g.home_member.valid() && world.group_of(g.home_member) == g.home &&
                         !world.group_leader(g.home) &&
                         world.group_size(g.home) < sim::kMaxGroupSize;
    if (home_ok && world.join_group(g.agent, g.home).ok()) return;  // own empties and dies
  }
  world.set_group_plan(g.own, g.plan);
}

void InstallationRules::leave(World& world, Teams& teams, std::vector<GameEvent>&) {
  for (auto& [key, w] : watches_) {
    for (Gatherer& g : w.gatherers) release(world, teams, g);
  }
  watches_.clear();
  gathering_.clear();
  for (const auto& [g, e] : evading_) {
    const bool ours =
        world.group_of(e.member) == g ||
        (world.group_size(g) > 0 && !world.group_leader(g) && world.group_plan(g) == sim::kNoPlan);
    if (ours) world.set_group_plan(g, e.plan);
  }
  evading_.clear();
  grid_->clear();
}

}  // namespace throng::game
