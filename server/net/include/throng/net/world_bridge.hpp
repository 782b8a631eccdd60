#pragma once
// Between the simulator and the network: quantizes the world into a protocol::View (stable
// wire ids, kinds, teams, flags), describes the scene for Welcome, and applies players' and
// operators' commands to the world on the simulation thread.

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "throng/net/server.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/sim/world.hpp"

namespace throng::net {

protocol::SceneInfo describe_scene(const sim::SceneDesc& scene);
protocol::Quantization quantization_for(const sim::SceneDesc& scene);

struct BridgeConfig {
  uint32_t player_team_size = 3;  // virtual followers given to each player's leader
  float player_speed = 1.6f;      // m/s at full input
};

class WorldBridge {
public:
  WorldBridge(sim::World& world, const BridgeConfig& config = {});

  // The world now, as the wire sees it. Allocates one View; O(agents).
  protocol::ViewPtr snapshot();

  // Applies commands from Server::take_commands(); answers through `server` (leaders,
  // operator results). Call once per tick before World::step().
  void apply(std::vector<Command> commands, Server& server);

  // Per-tick upkeep: steers players' leaders from their latest input.
  void before_step();

  [[nodiscard]] bool paused() const { return paused_; }
  // Assigns on first use; stable for as long as the agent lives, never handed out again.
  // (Asked for an agent already gone, it returns a fresh id that is not remembered.)
  [[nodiscard]] uint32_t wire_id(sim::AgentId id);

  // The wire tick of the next snapshot: world ticks plus ticks spent paused, so snapshot
  // ticks keep advancing while the world stands still.
  [[nodiscard]] uint32_t wire_tick() const;
  [[nodiscard]] int32_t mode() const { return mode_; }  // last SetMode argument
  [[nodiscard]] size_t player_count() const { return players_.size(); }
  // The wire id of a player's leader (nullopt: no such player).
  [[nodiscard]] std::optional<uint32_t> leader_wire_id(uint32_t session);

private:
  struct Player {
    sim::AgentId leader;
    sim::GroupId group = sim::kNoGroup;
    protocol::ClientInput input;
    std::vector<sim::AgentId> followers;
    uint8_t team = 0;
    std::optional<sim::Vec2> hold;  // where it stopped (no input): its target until input
  };

  void join(const PlayerJoined& joined, Server& server);
  void leave(uint32_t session);
  protocol::OperatorResult operate(const protocol::OperatorCommand& command, Server& server);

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
  BridgeConfig config_;
  protocol::Quantization quant_;
  bool paused_ = false;
  uint64_t paused_ticks_ = 0;
  int32_t mode_ = 0;
  uint32_t next_wire_id_ = 1;
  uint8_t next_team_ = 1;
  // By slot, not a hash map: snapshot() looks up every agent every time.
  std::vector<SlotWire> slots_;
  std::unordered_map<uint32_t, sim::AgentId> agents_;      // wire id → AgentId (operators)
  std::unordered_map<uint32_t, Player> players_;           // by session
  std::unordered_map<sim::GroupId, uint8_t> group_teams_;  // players' groups → team id
  std::unordered_set<uint64_t> player_leaders_;            // AgentId::packed()
};

}  // namespace throng::net
