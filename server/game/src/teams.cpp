#include "throng/game/teams.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "agent_grid.hpp"
#include "geometry.hpp"

namespace throng::game {

namespace {

using sim::AgentId;
using sim::Vec2;
using sim::World;

constexpr float kBoundsInset = 0.4f;    // m: spawned teammates stay this far inside the bounds
constexpr float kWallClearance = 0.4f;  // m: ... and this far from walls

struct Swatch {
  const char* name;
  uint32_t rgb;
};
// Distinct on a dark floor and for the common colour-vision deficiencies first (Okabe-Ito),
// then a few more.
constexpr std::array<Swatch, 12> kPalette{{{"Orange", 0xE69F00},
                                           {"Sky", 0x56B4E9},
                                           {"Green", 0x009E73},
                                           {"Yellow", 0xF0E442},
                                           {"Blue", 0x0072B2},
                                           {"Vermilion", 0xD55E00},
                                           {"Purple", 0xCC79A7},
                                           {"White", 0xF5F5F5},
                                           {"Lime", 0x9ACD32},
                                           {"Teal", 0x20B2AA},
                                           {"Coral", 0xFF7F50},
                                           {"Violet", 0x8A2BE2}}};

}  // namespace

std::string team_name(uint8_t id) {
  if (id == 0) return "none";
  if (id <= kPalette.size()) return kPalette[id - 1].name;
  return "Team " + std::to_string(id);
}

uint32_t team_color(uint8_t id) {
  if (id == 0) return 0x808080;
  if (id <= kPalette.size()) return kPalette[id - 1].rgb;
  // Beyond the palette: hues spaced by the golden angle, full saturation, 85% value.
  const double h = std::fmod(static_cast<double>(id) * 0.6180339887498949, 1.0) * 6.0;
  const double v = 0.85, x = v * (1.0 - std::fabs(std::fmod(h, 2.0) - 1.0));
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0:
      r = v, g = x;
      break;
    case 1:
      r = x, g = v;
      break;
    case 2:
      g = v, b = x;
      break;
    case 3:
      g = x, b = v;
      break;
    case 4:
      r = x, b = v;
      break;
    default:
      r = v, b = x;
      break;
  }
  const auto c = [](double u) { return static_cast<uint32_t>(std::lround(u * 255.0)); };
  return (c(r) << 16) | (c(g) << 8) | c(b);
}

Teams::Teams(const sim::TeamsDesc& desc) : desc_(desc), grid_(std::make_unique<AgentGrid>()) {}
Teams::~Teams() = default;
Teams::Teams(Teams&&) noexcept = default;
Teams& Teams::operator=(Teams&&) noexcept = default;

const Team* Teams::find(uint8_t team) const {
  const auto it = std::lower_bound(teams_.begin(), teams_.end(), team,
                                   [](const Team& t, uint8_t id) { return t.id < id; });
  return it != teams_.end() && it->id == team ? &*it : nullptr;
}

Team* Teams::find_mut(uint8_t team) {
  return const_cast<Team*>(static_cast<const Teams*>(this)->find(team));
}

std::optional<uint8_t> Teams::team_of_group(sim::GroupId group) const {
  if (group == sim::kNoGroup) return std::nullopt;
  for (const Team& t : teams_) {
    if (t.group == group) return t.id;
  }
  return std::nullopt;
}

std::optional<uint8_t> Teams::team_of(AgentId agent) const {
  if (const auto it = member_team_.find(agent.packed()); it != member_team_.end())
    return it->second;
  if (const auto it = leader_team_.find(agent.packed()); it != leader_team_.end())
    return it->second;
  return std::nullopt;
}

bool Teams::has_leader(AgentId leader) const {
  const auto it = leader_team_.find(leader.packed());
  if (it == leader_team_.end()) return false;
  const Team* t = find(it->second);
  return t != nullptr && t->leader_present;
}

uint32_t Teams::crowd_plan(const World& world) const {
  const size_t plans = world.scene().plans.size();
  if (desc_.plan != sim::kNoPlan && desc_.plan < plans) return desc_.plan;
  return plans > 0 ? 0 : sim::kNoPlan;
}

bool Teams::is_free(const World& world, size_t index) const {
  if (world.kinds()[index] != sim::AgentKind::Virtual) return false;
  const AgentId id = world.id_at(index);
  const uint64_t key = id.packed();
  if (member_team_.contains(key) || leader_team_.contains(key)) return false;
  if (world.group_leader(world.groups()[index])) return false;  // someone else's follower
  if (!cooldown_until_.empty()) {
    if (const auto it = cooldown_until_.find(key);
        it != cooldown_until_.end() && world.time() < it->second)
      return false;
  }
  return !(excluded_ && excluded_(id));
}

std::optional<uint8_t> Teams::allocate_id() {
  // Round robin from the last id handed out, so a team id that just disbanded is the last to
  // come back (clients may still show it for a moment).
  for (uint32_t k = 0; k < 255; ++k) {
    const auto id = static_cast<uint8_t>((next_id_ - 1 + k) % 255 + 1);
    if (find(id) == nullptr) {
      next_id_ = static_cast<uint8_t>(id % 255 + 1);
      return id;
    }
  }
  return std::nullopt;
}

AgentGrid& Teams::grid_for(const World& world) {
  // Positions do not change between steps, so one grid serves every recruitment of a tick.
  // Agents recruited or spawned since it was built are rechecked when taken.
  if (!grid_->built_for(world)) {
    grid_->build(world, std::max(desc_.recruit_radius, 1.0f),
                 [&](size_t i) { return is_free(world, i); });
  }
  return *grid_;
}

void Teams::ensure_group(World& world, Team& team) {
  const auto g = world.group_of(team.leader);
  if (!g) return;  // the leader is gone; the teammates stay in the old group until disband
  if (const auto l = world.group_leader(*g); l && *l == team.leader) {
    team.group = *g;
    return;
  }
  // The leader is not (or no longer) a group leader: a group of its own, which its teammates
  // join. A leader alone in its group keeps it (no group churn for a new tracked person).
  sim::GroupId group = *g;
  if (world.group_size(*g) > 1) {
    auto created = world.create_group(sim::kNoPlan);
    if (!created) return;
    group = *created;
  }
  if (!world.set_group_leader(group, team.leader).ok()) return;
  team.group = group;
  for (const AgentId m : team.members) world.join_group(m, group);
}

sim::Result<uint8_t> Teams::add_leader(World& world, AgentId leader) {
  if (!world.alive(leader)) return sim::Status::error(sim::ErrorCode::NotFound, "no such leader");
  if (const auto it = leader_team_.find(leader.packed()); it != leader_team_.end()) {
    Team& t = *find_mut(it->second);
    t.leader_present = true;  // cancels a pending disband
    ensure_group(world, t);
    return t.id;
  }
  if (member_team_.contains(leader.packed())) release(world, leader);  // a teammate promoted
  const auto id = allocate_id();
  if (!id) return sim::Status::error(sim::ErrorCode::Capacity, "all 255 team ids are in use");
  Team t;
  t.id = *id;
  t.leader = leader;
  t.next_recruit = world.time();
  const auto pos = std::lower_bound(teams_.begin(), teams_.end(), t.id,
                                    [](const Team& a, uint8_t b) { return a.id < b; });
  Team& team = *teams_.insert(pos, std::move(t));
  leader_team_[leader.packed()] = team.id;
  ensure_group(world, team);
  recruit(world, team);
  return team.id;
}

void Teams::remove_leader(World& world, AgentId leader) {
  const auto it = leader_team_.find(leader.packed());
  if (it == leader_team_.end()) return;
  Team& t = *find_mut(it->second);
  if (!t.leader_present) return;
  t.leader_present = false;
  t.disband_at = world.time() + desc_.disband_delay_s;
  if (desc_.disband_delay_s <= 0.0f) disband(world, t);
}

void Teams::disband(World& world, Team& team) {
  const uint32_t plan = crowd_plan(world);
  for (const AgentId m : team.members) {
    member_team_.erase(m.packed());
    // Teammates the team had to spawn leave with it: otherwise every visitor who came where
    // nobody was free would grow the crowd for good over a day's show.
    if (std::find(team.made.begin(), team.made.end(), m) != team.made.end()) {
      (void)world.despawn(m);
      continue;
    }
    if (world.group_of(m) == team.group) world.leave_group(m, plan);
  }
  leader_team_.erase(team.leader.packed());
  const uint8_t id = team.id;
  teams_.erase(
      std::find_if(teams_.begin(), teams_.end(), [&](const Team& t) { return t.id == id; }));
}

sim::Status Teams::release(World& world, AgentId teammate, float cooldown_s) {
  const auto it = member_team_.find(teammate.packed());
  if (it == member_team_.end())
    return sim::Status::error(sim::ErrorCode::NotFound, "release: not a teammate");
  Team& t = *find_mut(it->second);
  member_team_.erase(it);
  std::erase(t.members, teammate);
  std::erase(t.made, teammate);  // released into the crowd: it stays there
  const double now = world.time();
  t.next_recruit = std::max(t.next_recruit, now + desc_.reform_delay_s);
  if (cooldown_s > 0.0f) cooldown_until_[teammate.packed()] = now + cooldown_s;
  if (world.alive(teammate)) {
    if (auto g = world.leave_group(teammate, crowd_plan(world)); !g) return g.error();
  }
  return sim::Status::success();
}

void Teams::forget() {
  teams_.clear();
  member_team_.clear();
  leader_team_.clear();
  cooldown_until_.clear();
  grid_->clear();
  next_id_ = 1;
}

void Teams::update(World& world) {
  const double now = world.time();
  std::erase_if(cooldown_until_, [&](const auto& e) { return e.second <= now; });
  // Bookkeeping first, for every team; then disbands; then recruitment with one grid.
  for (Team& t : teams_) {
    const size_t before = t.members.size();
    std::erase_if(t.members, [&](AgentId m) {
      const bool gone = !world.alive(m) || world.group_of(m) != t.group;
      if (gone) member_team_.erase(m.packed());
      return gone;
    });
    if (t.members.size() < before) {
      t.next_recruit = std::max(t.next_recruit, now + desc_.reform_delay_s);
      std::erase_if(t.made, [&](AgentId m) {
        return std::find(t.members.begin(), t.members.end(), m) == t.members.end();
      });
    }
    if (t.leader_present && !world.alive(t.leader)) {
      t.leader_present = false;  // despawned without remove_leader: disband as if it left
      t.disband_at = now + desc_.disband_delay_s;
    }
    if (t.leader_present) ensure_group(world, t);
  }
  for (size_t k = teams_.size(); k-- > 0;) {
    if (!teams_[k].leader_present && now >= teams_[k].disband_at) disband(world, teams_[k]);
  }
  for (Team& t : teams_) {
    if (!t.leader_present || t.members.size() >= desc_.size || now < t.next_recruit) continue;
    recruit(world, t);
  }
}

void Teams::recruit(World& world, Team& team) {
  team.next_recruit = world.time() + desc_.reform_delay_s;
  const auto at = world.position(team.leader);
  if (!at || team.group == sim::kNoGroup || desc_.size == 0) return;
  const uint32_t room =
      sim::kMaxGroupSize - std::min(sim::kMaxGroupSize, world.group_size(team.group));
  uint32_t need = std::min(
      room,
      desc_.size - std::min<uint32_t>(desc_.size, static_cast<uint32_t>(team.members.size())));
  if (need == 0) return;
  if (desc_.recruit_radius > 0.0f) {
    AgentGrid& grid = grid_for(world);
    std::vector<AgentGrid::Hit> hits;
    grid.query(*at, desc_.recruit_radius, hits);
    for (const AgentGrid::Hit& h : hits) {
      if (need == 0) break;
      const AgentId c = grid.entry(h.entry).id;
      const auto i = world.index_of(c);
      if (!i || !is_free(world, *i)) continue;  // taken by an earlier team this tick
      if (!world.join_group(c, team.group).ok()) continue;
      team.members.push_back(c);
      member_team_[c.packed()] = team.id;
      ++team.recruited;
      --need;
    }
  }
  if (need > 0 && desc_.spawn_missing) spawn_missing(world, team, need);
}

void Teams::spawn_missing(World& world, Team& team, uint32_t count) {
  // Behind the leader at the follow distance, fanned out; where a wall or the bounds are in
  // the way, the next angle round the leader, then closer in.
  const sim::SceneDesc& scene = world.scene();
  const Vec2 at = *world.position(team.leader);
  const Vec2 forward = sim::normalized_or(*world.velocity(team.leader), {0.0f, 1.0f});
  const float d = std::max(0.6f, world.force_params().follow_distance);
  constexpr float kFan = 0.55f;  // rad between neighbours of the fan
  constexpr int kTries = 12;
  for (uint32_t k = 0; k < count; ++k) {
    const float centred = static_cast<float>(k) - 0.5f * static_cast<float>(count - 1);
    std::optional<Vec2> spot;
    for (int attempt = 0; attempt < 2 * kTries && !spot; ++attempt) {
      const float radius = attempt < kTries ? d : 0.5f * d;
      const float angle = std::numbers::pi_v<float> + kFan * centred +
                          2.0f * std::numbers::pi_v<float> * static_cast<float>(attempt % kTries) /
                              static_cast<float>(kTries);
      const Vec2 p = at + radius * rotated(forward, std::cos(angle), std::sin(angle));
      const Vec2 q = clamp_into(scene.bounds, p, kBoundsInset);
      if (reachable(scene, at, q, kWallClearance)) spot = q;
    }
    if (!spot) spot = at;  // the leader's own spot: the body force separates them
    sim::AgentSpawn s;
    s.position = *spot;
    s.group = team.group;
    const auto id = world.spawn(s);
    if (!id) return;  // group full or bounds: try again at the next recruitment
    team.members.push_back(*id);
    team.made.push_back(*id);
    member_team_[id->packed()] = team.id;
    ++team.spawned;
  }
}

}  // namespace throng::game
