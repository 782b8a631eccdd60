// WorldBridge: the simulator's world as the wire sees it, and players' and operators'
// commands applied to it. Runs on the simulation thread only.

#include "throng/net/world_bridge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <variant>

namespace throng::net {

namespace {

using sim::Vec2;

constexpr float kInputReach = 2.0f;      // m: the leader walks toward pos + input × this
constexpr float kInputDeadZone = 0.05f;  // |input| below this is no input: stop
constexpr float kFollowerRing = 1.0f;    // m: followers start around their leader
constexpr float kBoundsInset = 0.05f;    // m: targets and spawns stay inside the bounds
constexpr int32_t kMaxSpawnPerCommand = 1000;

// splitmix64 (Steele, Lea, Flood 2014): a well-mixed, reproducible number from a seed.
uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

float unit(uint64_t x) {  // [0, 1)
  return static_cast<float>(x >> 40) / static_cast<float>(1u << 24);
}

Vec2 clamp_into(const sim::Rect& r, Vec2 p) {
  return {std::clamp(p.x, r.min.x + kBoundsInset, r.max.x - kBoundsInset),
          std::clamp(p.y, r.min.y + kBoundsInset, r.max.y - kBoundsInset)};
}

// Where a player's leader appears: a point of one of the scene's spawn areas (places people
// can stand), chosen from the session id; the middle of the scene when it has none.
Vec2 spawn_point(const sim::SceneDesc& scene, uint32_t session) {
  const uint64_t h = mix(session);
  if (scene.spawners.empty()) {
    return clamp_into(scene.bounds, {0.5f * (scene.bounds.min.x + scene.bounds.max.x),
                                     0.5f * (scene.bounds.min.y + scene.bounds.max.y)});
  }
  const sim::Area& area = scene.spawners[h % scene.spawners.size()].area;
  const sim::Rect r = area.bounds();
  Vec2 p{r.min.x + unit(mix(h)) * r.width(), r.min.y + unit(mix(h + 1)) * r.height()};
  if (!area.contains(p)) p = area.is_circle() ? area.center : p;
  return clamp_into(scene.bounds, p);
}

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace

WorldBridge::WorldBridge(sim::World& world, const BridgeConfig& config)
    : world_(world), config_(config), quant_(quantization_for(world.scene())) {}

uint32_t WorldBridge::next_id() {
  // Never reused: the counter only grows (0 and kNoAgent are not ids). 2^32 spawns would
  // take years at thousands per second.
  const uint32_t id = next_wire_id_;
  next_wire_id_ = next_wire_id_ + 1 >= protocol::kNoAgent ? 1 : next_wire_id_ + 1;
  return id;
}

WorldBridge::SlotWire* WorldBridge::slot_wire(sim::AgentId id) {
  if (id.slot >= slots_.size()) slots_.resize(id.slot + 1);
  SlotWire& e = slots_[id.slot];
  if (e.wire != 0 && e.generation == id.generation) return &e;
  if (e.wire != 0 && id.generation < e.generation) return nullptr;
  if (e.wire != 0) agents_.erase(e.wire);  // the slot's previous agent is gone
  e = {id.generation, next_id(), 0};
  agents_.emplace(e.wire, id);
  return &e;
}

uint32_t WorldBridge::wire_id(sim::AgentId id) {
  SlotWire* e = slot_wire(id);
  return e ? e->wire : next_id();
}

uint32_t WorldBridge::wire_tick() const {
  return static_cast<uint32_t>(world_.tick() + paused_ticks_);
}

std::optional<uint32_t> WorldBridge::leader_wire_id(uint32_t session) {
  const auto it = players_.find(session);
  if (it == players_.end()) return std::nullopt;
  return wire_id(it->second.leader);
}

protocol::ViewPtr WorldBridge::snapshot() {
  const size_t n = world_.size();
  const auto px = world_.pos_x(), py = world_.pos_y();
  const auto vx = world_.vel_x(), vy = world_.vel_y();
  const auto kinds = world_.kinds();
  const auto groups = world_.groups();
  auto view = std::make_shared<protocol::View>();
  view->tick = wire_tick();
  view->agents.reserve(n);
  const float no_heading = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < n; ++i) {
    const sim::AgentId id = world_.id_at(i);
    SlotWire& slot = *slot_wire(id);  // live: never null
    const sim::GroupId g = groups[i];
    uint8_t team = 0, flags = 0;
    if (!group_teams_.empty()) {
      if (const auto t = group_teams_.find(g); t != group_teams_.end()) team = t->second;
    }
    if (const auto leader = world_.group_leader(g); leader && *leader == id) {
      flags |= protocol::kFlagLeader;
    }
    if (!player_leaders_.empty() && player_leaders_.contains(id.packed())) {
      flags |= protocol::kFlagPlayer;
    }
    // Heading follows the velocity; a stopped agent keeps the last one it had.
    const protocol::AgentState a =
        quant_.quantize(slot.wire, px[i], py[i], vx[i], vy[i], no_heading,
                        static_cast<protocol::WireKind>(kinds[i]), team, flags, slot.heading);
    slot.heading = a.heading;
    view->agents.push_back(a);
  }
  std::sort(
      view->agents.begin(), view->agents.end(),
      [](const protocol::AgentState& a, const protocol::AgentState& b) { return a.id < b.id; });
  return view;
}

void WorldBridge::apply(std::vector<Command> commands, Server& server) {
  for (auto& command : commands) {
    std::visit(Overloaded{
                   [&](const PlayerJoined& c) { join(c, server); },
                   [&](const PlayerLeft& c) { leave(c.session); },
                   [&](const PlayerInput& c) {
                     if (const auto it = players_.find(c.session); it != players_.end()) {
                       it->second.input = c.input;
                     }
                   },
                   [&](const OperatorRequest& c) {
                     server.send_operator_result(c.session, operate(c.command, server));
                   },
                   [&](const TracksReceived&) {},
               },
               command);
  }
}

void WorldBridge::join(const PlayerJoined& joined, Server& server) {
  if (players_.contains(joined.session)) return;
  const sim::SceneDesc& scene = world_.scene();
  const Vec2 at = spawn_point(scene, joined.session);
  const auto group = world_.create_group(sim::kNoPlan);
  if (!group) return;
  sim::AgentSpawn ls;
  ls.position = at;
  ls.desired_speed = config_.player_speed;
  ls.group = *group;
  const auto leader = world_.spawn(ls);
  if (!leader) return;  // the group dies with no members
  world_.set_group_leader(*group, *leader);
  Player p;
  p.leader = *leader;
  p.group = *group;
  const uint32_t n = std::min(config_.player_team_size, sim::kMaxGroupSize - 1);
  for (uint32_t k = 0; k < n; ++k) {
    const float angle = 2.0f * std::numbers::pi_v<float> * static_cast<float>(k) /
                        static_cast<float>(std::max(1u, n));
    sim::AgentSpawn fs;
    fs.position = clamp_into(scene.bounds, {at.x + kFollowerRing * std::cos(angle),
                                            at.y + kFollowerRing * std::sin(angle)});
    fs.group = *group;
    if (const auto f = world_.spawn(fs)) p.followers.push_back(*f);
  }
  world_.set_group_target(*group, at);  // stand until the first input
  p.hold = at;
  p.team = next_team_;
  next_team_ = next_team_ == 255 ? 1 : static_cast<uint8_t>(next_team_ + 1);
  group_teams_[*group] = p.team;
  player_leaders_.insert(leader->packed());
  const uint32_t wire = wire_id(*leader);
  players_.emplace(joined.session, std::move(p));
  server.assign_leader(joined.session, wire);
}

void WorldBridge::leave(uint32_t session) {
  const auto it = players_.find(session);
  if (it == players_.end()) return;
  Player& p = it->second;
  for (const sim::AgentId f : p.followers) world_.despawn(f);  // stale ids: NotFound, fine
  world_.despawn(p.leader);
  group_teams_.erase(p.group);
  player_leaders_.erase(p.leader.packed());
  players_.erase(it);
}

protocol::OperatorResult WorldBridge::operate(const protocol::OperatorCommand& c, Server& server) {
  protocol::OperatorResult r;
  r.request_id = c.request_id;
  const auto done = [&](bool ok, std::string message) {
    r.ok = ok;
    r.message = std::move(message);
    return r;
  };
  const sim::SceneDesc& scene = world_.scene();
  switch (c.op) {
    case protocol::OperatorOp::Pause:
      paused_ = true;
      return done(true, "paused");
    case protocol::OperatorOp::Resume:
      paused_ = false;
      return done(true, "resumed");
    case protocol::OperatorOp::SetMode: {
      mode_ = c.arg;
      protocol::Event e;
      e.kind = protocol::EventKind::ModeChange;
      e.tick = wire_tick();
      e.value = c.arg;
      e.text = c.text;
      server.publish_event(e);
      return done(true, "mode " + std::to_string(c.arg));
    }
    case protocol::OperatorOp::SpawnAgents: {
      if (c.arg < 1 || c.arg > kMaxSpawnPerCommand) {
        return done(false, "spawn count must be 1.." + std::to_string(kMaxSpawnPerCommand));
      }
      const Vec2 at{c.x, c.y};
      if (!sim::is_finite(at) || !scene.bounds.contains(at)) {
        return done(false, "spawn point outside the scene");
      }
      // A disc that holds them at about two agents per square metre.
      const float radius = std::sqrt(static_cast<float>(c.arg) / 2.0f);
      const uint32_t plan = scene.plans.empty() ? sim::kNoPlan : 0;
      int32_t spawned = 0;
      const uint64_t seed = mix(c.request_id) ^ world_.tick();
      for (int32_t k = 0; k < c.arg; ++k) {
        const uint64_t h = mix(seed + static_cast<uint64_t>(k));
        const float rr = radius * std::sqrt(unit(h));
        const float angle = 2.0f * std::numbers::pi_v<float> * unit(mix(h));
        sim::AgentSpawn s;
        s.position =
            clamp_into(scene.bounds, {at.x + rr * std::cos(angle), at.y + rr * std::sin(angle)});
        s.plan = plan;
        if (world_.spawn(s)) ++spawned;
      }
      return done(spawned > 0, "spawned " + std::to_string(spawned) + " agents");
    }
    case protocol::OperatorOp::DespawnAgent: {
      const auto wire = static_cast<uint32_t>(c.arg);
      const auto it = agents_.find(wire);
      if (it == agents_.end() || !world_.alive(it->second)) {
        return done(false, "no agent " + std::to_string(wire));
      }
      for (const auto& [session, p] : players_) {
        const bool theirs =
            p.leader == it->second ||
            std::find(p.followers.begin(), p.followers.end(), it->second) != p.followers.end();
        if (theirs) return done(false, "agent " + std::to_string(wire) + " belongs to a player");
      }
      world_.despawn(it->second);
      return done(true, "despawned agent " + std::to_string(wire));
    }
    case protocol::OperatorOp::KickClient:
      return done(false, "kicking is the network layer's job");  // Server handles it
    case protocol::OperatorOp::Reset:
    case protocol::OperatorOp::DespawnArea:
    case protocol::OperatorOp::SetForceParam:
    case protocol::OperatorOp::MoveZone:
      return done(false, "operator command not supported yet");  // protocol v2: lead routes
  }
  return done(false, "unknown operator command");
}

void WorldBridge::before_step() {
  if (paused_) ++paused_ticks_;
  const sim::Rect& bounds = world_.scene().bounds;
  for (auto& [session, p] : players_) {
    const auto pos = world_.position(p.leader);
    if (!pos) continue;
    Vec2 d{static_cast<float>(p.input.move_x) / 32767.0f,
           static_cast<float>(p.input.move_y) / 32767.0f};
    const float len = sim::length(d);
    if (len > 1.0f) d = (1.0f / len) * d;
    // A point target a few steps ahead: the group's leader walks to it, its team follows.
    // Without input the target is where the leader stopped, and stays there: a leader that
    // is pushed walks back rather than drifting away with the push.
    Vec2 target;
    if (len < kInputDeadZone) {
      if (!p.hold) p.hold = *pos;
      target = *p.hold;
    } else {
      p.hold.reset();
      target = *pos + kInputReach * d;
    }
    world_.set_group_target(p.group, clamp_into(bounds, target));
  }
}

}  // namespace throng::net
