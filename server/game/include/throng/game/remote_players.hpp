#pragma once
// Remote players' leaders: one Remote agent per connected player, moved by the server from the
// player's input (direction and speed fraction), within server-side limits on speed and
// acceleration so that a client can steer but never teleport. The agent is kinematic (the
// simulator does not integrate Remote agents) and stops at walls and the scene bounds.

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "throng/protocol/packet.hpp"
#include "throng/sim/scene.hpp"
#include "throng/sim/world.hpp"

namespace throng::game {

class RemotePlayers {
public:
  RemotePlayers(const sim::PlayersDesc& desc, const sim::SceneDesc& scene);

  // Spawns the player's leader at a spawn point chosen from the session id (one of the
  // scene's spawner areas; the middle of the scene when it has none). Idempotent.
  sim::Result<sim::AgentId> join(sim::World& world, uint32_t session);
  // Removes the player's leader; returns it (already despawned) so teams can disband.
  std::optional<sim::AgentId> leave(sim::World& world, uint32_t session);
  void set_input(uint32_t session, const protocol::ClientInput& input);

  // Once per tick, before World::step(): v moves toward input × max_speed by at most
  // max_accel × dt; the leader moves by v × dt unless that crosses a wall (then it stops).
  void step(sim::World& world);

  [[nodiscard]] std::optional<sim::AgentId> leader(uint32_t session) const;
  [[nodiscard]] bool is_player_leader(sim::AgentId agent) const;
  [[nodiscard]] size_t size() const { return players_.size(); }
  [[nodiscard]] uint64_t wall_stops() const { return wall_stops_; }
  void forget() { players_.clear(); }  // the world was rebuilt
  [[nodiscard]] protocol::ClientInput input(uint32_t session) const;

private:
  struct Player {
    sim::AgentId agent;
    protocol::ClientInput input;
    sim::Vec2 velocity{0, 0};
  };

  sim::PlayersDesc desc_;
  const sim::SceneDesc* scene_;
  std::map<uint32_t, Player> players_;  // by session: ordered, so stepping is deterministic
  uint64_t wall_stops_ = 0;
};

// splitmix64 (Steele, Lea, Flood 2014): a well-mixed, reproducible number from a seed; the
// game's placements derive from it so that they are a function of their inputs only.
uint64_t mix64(uint64_t x);
float unit_float(uint64_t x);  // [0, 1) from the top 24 bits

}  // namespace throng::game
