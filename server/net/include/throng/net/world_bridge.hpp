#pragma once
// Between the simulator and the network: quantizes the world into a protocol::View (stable
// wire ids, kinds, teams, flags), describes the scene for Welcome, and applies players' and
// operators' commands to the world on the simulation thread.

#include <cstdint>
#include <unordered_map>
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
  [[nodiscard]] uint32_t wire_id(sim::AgentId id);  // assigns on first use

private:
  sim::World& world_;
  BridgeConfig config_;
  protocol::Quantization quant_;
  bool paused_ = false;
  uint32_t next_wire_id_ = 1;
  std::unordered_map<uint64_t, uint32_t> wire_ids_;  // AgentId::packed() → wire id
  struct Player {
    sim::AgentId leader;
    sim::GroupId group = sim::kNoGroup;
    protocol::ClientInput input;
  };
  std::unordered_map<uint32_t, Player> players_;  // by session
  std::vector<uint16_t> headings_;                // last heading per slot, for stopped agents
};

}  // namespace throng::net
