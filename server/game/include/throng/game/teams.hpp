#pragma once
// Leaders and their teams [R2014 sec. 1: "games where several real players lead teams of
// virtual team-mates"]. Every tracked person and every remote player's agent is a leader: it
// leads a group of its own (World::set_group_leader) and gets `size` virtual teammates, who
// follow it with the group force (followers aim at the leader's look-ahead point and stand
// around it at follow_distance, params.hpp), so the team forms around and behind the leader.
//
// Teammates are recruited from free virtual agents near the leader first (nearest first,
// within recruit_radius); the rest are spawned beside the leader when spawn_missing. A team
// short of members (despawned, captured) recruits again every reform_delay_s. When the leader
// leaves, the team disbands back into the crowd after disband_delay_s, unless the same leader
// (same AgentId: a ghost re-associated) comes back before.
//
// Deterministic: teams are kept in id order, candidates are taken nearest first with ties by
// slot, time is World::time(); no randomness. One grid pass per tick serves every team that
// recruits in that tick (AgentGrid).
//
// Not thread-safe: call from the simulation thread, between World::step() calls.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "throng/sim/game_desc.hpp"
#include "throng/sim/status.hpp"
#include "throng/sim/world.hpp"

namespace throng::game {

class AgentGrid;

struct Team {
  uint8_t id = 0;  // 1..255
  sim::AgentId leader;
  sim::GroupId group = sim::kNoGroup;  // the leader's group; the teammates are its followers
  std::vector<sim::AgentId> members;   // virtual teammates, in the order they joined
  bool leader_present = true;          // false: the leader left; disbanding at disband_at
  double disband_at = 0.0;             // s (World::time)
  double next_recruit = 0.0;           // s: the next recruitment, when short of members
  uint32_t recruited = 0;              // teammates taken from the crowd, ever
  uint32_t spawned = 0;                // teammates spawned, ever
  std::vector<sim::AgentId> made;      // members the team spawned (they leave with it)
};

// A team's name and colour for clients (protocol::TeamInfo): a fixed palette by id, so every
// server and every replay names and paints a team alike.
[[nodiscard]] std::string team_name(uint8_t id);
[[nodiscard]] uint32_t team_color(uint8_t id);  // 0xRRGGBB

class Teams {
public:
  // Agents the caller does not want recruited or steered by the game (fusion's ghosts, agents
  // an operator pinned): true means "not free".
  using Excluded = std::function<bool(sim::AgentId)>;

  explicit Teams(const sim::TeamsDesc& desc);
  ~Teams();
  Teams(Teams&&) noexcept;
  Teams& operator=(Teams&&) noexcept;

  void set_excluded(Excluded excluded) { excluded_ = std::move(excluded); }
  [[nodiscard]] const sim::TeamsDesc& desc() const { return desc_; }

  // Makes `leader` the leader of a team (recruiting and spawning its teammates now) and
  // returns its team id. Idempotent: a leader that already has a team gets the same id back,
  // and a pending disband is cancelled. NotFound: no such agent; Capacity: 255 teams exist.
  sim::Result<uint8_t> add_leader(sim::World& world, sim::AgentId leader);
  // Starts the disband timer (idempotent: a second call does not extend it). With a delay of
  // 0 the team disbands at once.
  void remove_leader(sim::World& world, sim::AgentId leader);
  // True while the leader leads a team that is not disbanding.
  [[nodiscard]] bool has_leader(sim::AgentId leader) const;

  // Once per tick before World::step(): drops dead or departed teammates, notices leaders that
  // vanished (despawned without remove_leader: disband timer), disbands teams whose delay
  // ran out, and recruits for teams short of members whose reform time has come.
  void update(sim::World& world);

  // Takes one teammate out of its team into the crowd (leave_group onto the disband plan);
  // it cannot be recruited again for cooldown_s. NotFound: not a teammate.
  sim::Status release(sim::World& world, sim::AgentId teammate, float cooldown_s = 0.0f);

  // The world was rebuilt: every id is stale. Drops all teams without touching any world.
  void forget();

  [[nodiscard]] std::span<const Team> teams() const { return teams_; }
  [[nodiscard]] const Team* find(uint8_t team) const;
  [[nodiscard]] std::optional<uint8_t> team_of_group(sim::GroupId group) const;
  // The team of a teammate or of a leader (also while disbanding).
  [[nodiscard]] std::optional<uint8_t> team_of(sim::AgentId agent) const;

  // A free agent: virtual, in no team, in a group without a leader, not excluded by the
  // caller, not cooling down after a release. `index` is a dense index of `world`.
  [[nodiscard]] bool is_free(const sim::World& world, size_t index) const;

  // The plan disbanded and released teammates walk: desc.plan, else the scene's first plan,
  // else none.
  [[nodiscard]] uint32_t crowd_plan(const sim::World& world) const;

private:
  Team* find_mut(uint8_t team);
  void recruit(sim::World& world, Team& team);
  void spawn_missing(sim::World& world, Team& team, uint32_t count);
  void disband(sim::World& world, Team& team);
  void ensure_group(sim::World& world, Team& team);
  AgentGrid& grid_for(const sim::World& world);
  std::optional<uint8_t> allocate_id();

  sim::TeamsDesc desc_;
  Excluded excluded_;
  std::vector<Team> teams_;                            // sorted by id
  std::unordered_map<uint64_t, uint8_t> member_team_;  // packed id -> team (teammates)
  std::unordered_map<uint64_t, uint8_t> leader_team_;  // packed id -> team (leaders)
  std::map<uint64_t, double> cooldown_until_;          // packed id -> s
  uint8_t next_id_ = 1;                                // where the search for a free id starts
  std::unique_ptr<AgentGrid> grid_;
};

}  // namespace throng::game
