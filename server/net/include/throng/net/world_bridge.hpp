#pragma once
// Between the simulator and the network: quantizes the world into a protocol::View (stable
// wire ids, kinds, teams, flags) and describes the scene for Welcome. What the agents mean to
// the show (teams, players, ghosts) comes from the director (server/game) as Labels; the
// bridge only knows how to put them on the wire.

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "throng/protocol/control.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/sim/world.hpp"

namespace throng::net {

protocol::SceneInfo describe_scene(const sim::SceneDesc& scene);
protocol::Quantization quantization_for(const sim::SceneDesc& scene);

// Who is who, for one snapshot. Small: teams and special agents only, not the crowd.
struct Labels {
  std::unordered_map<sim::GroupId, uint8_t> group_teams;  // a team's group → team id
  std::unordered_set<uint64_t> players;                   // AgentId::packed() of players' leaders
  std::unordered_set<uint64_t> ghosts;                    // tracked people the cameras lost
};

class WorldBridge {
public:
  explicit WorldBridge(sim::World& world);

  // The world now, as the wire sees it. Allocates one View; O(agents). Ghosts go out as
  // Tracked with kFlagGhost: to a client they are still the person, drawn as lost.
  protocol::ViewPtr snapshot(const Labels& labels = {});

  // Assigns on first use; stable for as long as the agent lives, never handed out again.
  // (Asked for an agent already gone, it returns a fresh id that is not remembered.)
  [[nodiscard]] uint32_t wire_id(sim::AgentId id);
  // The agent with this wire id, if it is alive.
  [[nodiscard]] std::optional<sim::AgentId> agent_of(uint32_t wire) const;

  // Gives every live agent its wire id, in array order (once per tick: ids then follow from
  // the world's history alone, not from when snapshots were taken). O(agents).
  void assign_ids();

  // A tick spent paused: the world did not step, but wire ticks go on.
  void paused_tick() { ++tick_offset_; }
  // The world was rebuilt (its ticks start again at 0): every agent gets a new wire id, and
  // wire ticks keep increasing so that clients' baselines stay ordered.
  void world_rebuilt(uint64_t ticks_before);

  // The wire tick of the next snapshot: world ticks plus ticks spent paused and ticks of
  // worlds before a reset, so snapshot ticks keep advancing while the world stands still.
  [[nodiscard]] uint32_t wire_tick() const;

private:
  struct SlotWire {
    uint32_t generation = 0;
    uint32_t wire = 0;     // 0: none yet
    uint16_t heading = 0;  // last heading sent, for when it stands still
  };
  // The slot's record for the agent, made on first sight; null for an agent already gone
  // (an older generation than the slot's).
  SlotWire* slot_wire(sim::AgentId id);
  uint32_t next_id();

  sim::World& world_;
  protocol::Quantization quant_;
  uint64_t tick_offset_ = 0;
  uint32_t next_wire_id_ = 1;
  // By slot, not a hash map: snapshot() looks up every agent every time.
  std::vector<SlotWire> slots_;
  std::unordered_map<uint32_t, sim::AgentId> agents_;  // wire id → AgentId (operators)
};

}  // namespace throng::net
