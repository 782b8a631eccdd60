#include "throng/game/remote_players.hpp"

#include <algorithm>
#include <cmath>

#include "geometry.hpp"

namespace throng::game {

namespace {

using sim::Vec2;

constexpr float kBoundsInset = 0.05f;  // m: leaders stay this far inside the bounds
constexpr float kInputScale = 32767.0f;

Vec2 spawn_point(const sim::SceneDesc& scene, uint32_t session) {
  const uint64_t h = mix64(session);
  if (scene.spawners.empty()) {
    return clamp_into(scene.bounds,
                      {0.5f * (scene.bounds.min.x + scene.bounds.max.x),
                       0.5f * (scene.bounds.min.y + scene.bounds.max.y)},
                      kBoundsInset);
  }
  const sim::Area& area = scene.spawners[h % scene.spawners.size()].area;
  const sim::Rect r = area.bounds();
  Vec2 p{r.min.x + unit_float(mix64(h)) * r.width(),
         r.min.y + unit_float(mix64(h + 1)) * r.height()};
  if (!area.contains(p)) p = area.is_circle() ? area.center : p;
  return clamp_into(scene.bounds, p, kBoundsInset);
}

}  // namespace

uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

float unit_float(uint64_t x) {
  return static_cast<float>(x >> 40) / static_cast<float>(1u << 24);
}

RemotePlayers::RemotePlayers(const sim::PlayersDesc& desc, const sim::SceneDesc& scene)
    : desc_(desc), scene_(&scene) {}

sim::Result<sim::AgentId> RemotePlayers::join(sim::World& world, uint32_t session) {
  if (const auto it = players_.find(session); it != players_.end()) return it->second.agent;
  sim::AgentSpawn s;
  s.position = spawn_point(*scene_, session);
  s.kind = sim::AgentKind::Remote;
  auto agent = world.spawn(s);
  if (!agent) return agent.error();
  players_.emplace(session, Player{*agent, {}, {0, 0}});
  return *agent;
}

std::optional<sim::AgentId> RemotePlayers::leave(sim::World& world, uint32_t session) {
  const auto it = players_.find(session);
  if (it == players_.end()) return std::nullopt;
  const sim::AgentId agent = it->second.agent;
  (void)world.despawn(agent);  // NotFound after a reset: fine
  players_.erase(it);
  return agent;
}

void RemotePlayers::set_input(uint32_t session, const protocol::ClientInput& input) {
  if (const auto it = players_.find(session); it != players_.end()) it->second.input = input;
}

void RemotePlayers::step(sim::World& world) {
  const auto dt = static_cast<float>(scene_->sim.dt);
  const float dv_max = desc_.max_accel * dt;
  for (auto& [session, p] : players_) {
    const auto pos = world.position(p.agent);
    if (!pos) continue;
    Vec2 d{static_cast<float>(p.input.move_x) / kInputScale,
           static_cast<float>(p.input.move_y) / kInputScale};
    const float len = sim::length(d);
    if (len > 1.0f) d = (1.0f / len) * d;  // a longer stick is full speed, not more
    const Vec2 wanted = desc_.max_speed * d;
    Vec2 dv = wanted - p.velocity;
    const float dv_len = sim::length(dv);
    if (dv_len > dv_max) dv = (dv_max / dv_len) * dv;
    p.velocity = p.velocity + dv;
    Vec2 next = clamp_into(scene_->bounds, *pos + dt * p.velocity, kBoundsInset);
    if (!world.path_clear(*pos, next)) {
      next = *pos;  // a wall: stop, as the integrator does for virtual agents
      p.velocity = {0, 0};
      ++wall_stops_;
    }
    (void)world.set_external_state(p.agent, next, p.velocity);
  }
}

std::optional<sim::AgentId> RemotePlayers::leader(uint32_t session) const {
  const auto it = players_.find(session);
  if (it == players_.end()) return std::nullopt;
  return it->second.agent;
}

protocol::ClientInput RemotePlayers::input(uint32_t session) const {
  const auto it = players_.find(session);
  return it == players_.end() ? protocol::ClientInput{} : it->second.input;
}

bool RemotePlayers::is_player_leader(sim::AgentId agent) const {
  return std::any_of(players_.begin(), players_.end(),
                     [&](const auto& e) { return e.second.agent == agent; });
}

}  // namespace throng::game
