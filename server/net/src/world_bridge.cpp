// WorldBridge: the simulator's world as the wire sees it. Runs on the simulation thread only.

#include "throng/net/world_bridge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <variant>

namespace throng::net {

WorldBridge::WorldBridge(sim::World& world)
    : world_(world), quant_(quantization_for(world.scene())) {}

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

std::optional<sim::AgentId> WorldBridge::agent_of(uint32_t wire) const {
  const auto it = agents_.find(wire);
  if (it == agents_.end() || !world_.alive(it->second)) return std::nullopt;
  return it->second;
}

uint32_t WorldBridge::wire_tick() const {
  return static_cast<uint32_t>(world_.tick() + tick_offset_);
}

void WorldBridge::assign_ids() {
  const size_t n = world_.size();
  for (size_t i = 0; i < n; ++i) (void)slot_wire(world_.id_at(i));
}

void WorldBridge::world_rebuilt(uint64_t ticks_before) {
  tick_offset_ += ticks_before;
  slots_.clear();  // the new world's slots and generations start again
  agents_.clear();
}

protocol::ViewPtr WorldBridge::snapshot(const Labels& labels) {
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
    SlotWire* found = slot_wire(id);
    if (found == nullptr) continue;  // cannot happen for a live agent; never dereference null
    SlotWire& slot = *found;
    const sim::GroupId g = groups[i];
    uint8_t team = 0, flags = 0;
    auto kind = static_cast<protocol::WireKind>(kinds[i]);
    if (!labels.group_teams.empty()) {
      if (const auto t = labels.group_teams.find(g); t != labels.group_teams.end())
        team = t->second;
    }
    if (const auto leader = world_.group_leader(g); leader && *leader == id) {
      flags |= protocol::kFlagLeader;
    }
    if (!labels.players.empty() && labels.players.contains(id.packed())) {
      flags |= protocol::kFlagPlayer;
    }
    if (!labels.ghosts.empty() && labels.ghosts.contains(id.packed())) {
      flags |= protocol::kFlagGhost;
      kind = protocol::WireKind::Tracked;
    }
    // Heading follows the velocity; a stopped agent keeps the last one it had.
    const protocol::AgentState a = quant_.quantize(slot.wire, px[i], py[i], vx[i], vy[i],
                                                   no_heading, kind, team, flags, slot.heading);
    slot.heading = a.heading;
    view->agents.push_back(a);
  }
  std::sort(
      view->agents.begin(), view->agents.end(),
      [](const protocol::AgentState& a, const protocol::AgentState& b) { return a.id < b.id; });
  return view;
}

}  // namespace throng::net
