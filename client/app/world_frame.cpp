#include "world_frame.hpp"

#include <algorithm>
#include <cmath>

namespace throng::client_app {

render::FloorPlan floor_plan(const protocol::SceneInfo& scene) {
  render::FloorPlan p;
  p.name = scene.name;
  p.min_x = scene.min_x;
  p.min_y = scene.min_y;
  p.max_x = scene.max_x;
  p.max_y = scene.max_y;
  p.walls.reserve(scene.walls.size());
  for (const auto& w : scene.walls) p.walls.push_back({w.ax, w.ay, w.bx, w.by});
  p.zones.reserve(scene.zones.size());
  for (const auto& z : scene.zones) p.zones.push_back({z.name, z.min_x, z.min_y, z.max_x, z.max_y});
  p.teams.reserve(scene.teams.size());
  for (const auto& t : scene.teams) p.teams.push_back({t.id, t.name, t.color_rgb});
  return p;
}

namespace {

// SceneInfo's own operator== is deleted (its parts have none), so field by field here.
bool same_scene(const protocol::SceneInfo& a, const protocol::SceneInfo& b) {
  auto same_wall = [](const protocol::WallInfo& p, const protocol::WallInfo& q) {
    return p.ax == q.ax && p.ay == q.ay && p.bx == q.bx && p.by == q.by;
  };
  auto same_zone = [](const protocol::ZoneInfo& p, const protocol::ZoneInfo& q) {
    return p.name == q.name && p.min_x == q.min_x && p.min_y == q.min_y && p.max_x == q.max_x &&
           p.max_y == q.max_y;
  };
  auto same_team = [](const protocol::TeamInfo& p, const protocol::TeamInfo& q) {
    return p.id == q.id && p.name == q.name && p.color_rgb == q.color_rgb;
  };
  return a.name == b.name && a.min_x == b.min_x && a.min_y == b.min_y && a.max_x == b.max_x &&
         a.max_y == b.max_y &&
         std::equal(a.walls.begin(), a.walls.end(), b.walls.begin(), b.walls.end(), same_wall) &&
         std::equal(a.zones.begin(), a.zones.end(), b.zones.begin(), b.zones.end(), same_zone) &&
         std::equal(a.teams.begin(), a.teams.end(), b.teams.begin(), b.teams.end(), same_team);
}

}  // namespace

const render::FloorPlan* PlanCache::update(const std::optional<protocol::Welcome>& welcome) {
  if (welcome && (!have_ || !same_scene(welcome->scene, scene_))) {
    scene_ = welcome->scene;
    plan_ = floor_plan(scene_);
    have_ = true;
  }
  return plan();
}

void build_instances(std::span<const client::RenderAgent> agents, const Marks& marks,
                     std::vector<render::AgentInstance>& out) {
  out.resize(agents.size());
  for (size_t i = 0; i < agents.size(); ++i) {
    const auto& a = agents[i];
    auto& o = out[i];
    o.id = a.id;
    o.x = a.x;
    o.y = a.y;
    o.heading = a.heading;
    o.kind = a.kind;
    o.team = a.team;
    o.flags = a.flags;
    o.mark = 0;
    if (a.id == marks.own_leader) o.mark |= render::kMarkOwnLeader;
    if (a.id == marks.followed) o.mark |= render::kMarkFollowed;
  }
}

void count_kinds(std::span<const render::AgentInstance> agents, render::Hud& hud) {
  uint32_t counts[3] = {0, 0, 0};
  uint32_t ghosts = 0;
  for (const auto& a : agents) {
    if (a.kind == static_cast<uint8_t>(render::AgentKind::Tracked) &&
        (a.flags & render::kAgentGhost) != 0) {
      ++ghosts;
    } else if (a.kind < 3) {
      ++counts[a.kind];
    }
  }
  hud.virtual_agents = counts[0];
  hud.tracked_agents = counts[1];
  hud.remote_agents = counts[2];
  hud.ghosts = ghosts;
  hud.people = counts[1] + ghosts;
}

uint32_t choose_followed(std::span<const client::RenderAgent> agents, uint32_t own_leader,
                         uint32_t previous) {
  constexpr uint32_t none = protocol::kNoAgent;
  bool have_previous = false;
  uint32_t tracked = none, ghost = none, remote = none;
  for (const auto& a : agents) {
    if (a.id == own_leader) return own_leader;
    if (a.id == previous) have_previous = true;
    if ((a.flags & render::kAgentLeader) == 0) continue;
    if (a.kind == static_cast<uint8_t>(render::AgentKind::Tracked)) {
      uint32_t& best = (a.flags & render::kAgentGhost) != 0 ? ghost : tracked;
      best = std::min(best, a.id);
    } else if (a.kind == static_cast<uint8_t>(render::AgentKind::Remote)) {
      remote = std::min(remote, a.id);
    }
  }
  if (have_previous && previous != none) return previous;
  if (tracked != none) return tracked;
  if (ghost != none) return ghost;
  return remote;
}

const render::AgentInstance* find_instance(std::span<const render::AgentInstance> agents,
                                           uint32_t id) {
  for (const auto& a : agents) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

bool viewport_worth_sending(const protocol::Viewport& v, const render::FloorPlan* plan,
                            bool sent_before) {
  const bool finite = std::isfinite(v.min_x) && std::isfinite(v.min_y) && std::isfinite(v.max_x) &&
                      std::isfinite(v.max_y);
  if (!finite || !(v.max_x > v.min_x) || !(v.max_y > v.min_y)) return false;
  if (sent_before) return true;
  if (plan == nullptr) return false;
  const bool shows_all = v.min_x <= plan->min_x && v.min_y <= plan->min_y &&
                         v.max_x >= plan->max_x && v.max_y >= plan->max_y;
  return !shows_all;
}

protocol::ClientInput to_client_input(float move_x, float move_y) {
  if (!std::isfinite(move_x) || !std::isfinite(move_y)) return {};
  const float len = std::hypot(move_x, move_y);
  if (len > 1.0f) {
    move_x /= len;
    move_y /= len;
  }
  auto q = [](float v) {
    return static_cast<int16_t>(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f));
  };
  protocol::ClientInput in;
  in.move_x = q(move_x);
  in.move_y = q(move_y);
  return in;
}

}  // namespace throng::client_app
