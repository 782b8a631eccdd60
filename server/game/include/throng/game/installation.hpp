#pragma once
// Installation mode: the crowd wanders its plans and reacts to visitors (tracked people).
//
// Evade: a free agent within evade_radius of a visitor makes its whole group step away: the
// group gets a short direct target away from the visitor (out to evade_radius + 1 m), and
// its plan back when it has got there (or after a few seconds) and no visitor is near.
// Whole groups, because a wander group walks together: pulling one member out would leave
// its friends walking into the visitor.
//
// Curious: a visitor standing still (speed < still_speed for still_seconds) draws up to
// curious_max free agents within curious_radius (nearest first), each to its own point of a
// ring at gather_distance around the visitor; they stand there facing in (they arrive walking
// inwards). Single agents, not groups: each needs its own point of the ring. An agent of a
// multi-member group leaves it (leave_group) and rejoins it (join_group) when released, if it
// still exists; a single agent keeps its own group, whose plan is put back. They are released
// when the visitor walks on (speed above still_speed) or leaves.
//
// Plans are restored with World::set_group_plan, which restarts a plan from its first goal
// (a random goal for Random plans).

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "throng/game/modes.hpp"

namespace throng::game {

class AgentGrid;

class InstallationRules final : public ModeRules {
public:
  explicit InstallationRules(const sim::InstallationDesc& desc);
  ~InstallationRules() override;

  [[nodiscard]] sim::GameMode mode() const override { return sim::GameMode::Installation; }
  void enter(sim::World& world, Teams& teams, std::vector<GameEvent>& out) override;
  void update(sim::World& world, Teams& teams, std::span<const Visitor> visitors,
              std::vector<GameEvent>& out) override;
  void leave(sim::World& world, Teams& teams, std::vector<GameEvent>& out) override;

  // Agents now gathered around (or walking to) the visitor; 0 for unknown visitors.
  [[nodiscard]] size_t gathered(sim::AgentId visitor) const;
  [[nodiscard]] std::vector<sim::AgentId> gatherers(sim::AgentId visitor) const;
  [[nodiscard]] size_t evading_groups() const { return evading_.size(); }

private:
  struct Evading {
    sim::AgentId member;  // a member when the group was sent (to tell a reused group id)
    uint32_t plan;        // the group's plan before
    double until;         // s: recheck then
  };
  struct Gatherer {
    sim::AgentId agent;
    sim::GroupId own;          // the group it stands in while gathered
    sim::GroupId home;         // the group it left (kNoGroup: it was alone; own is home)
    sim::AgentId home_member;  // another member of home, to tell a reused group id
    uint32_t plan;             // home's plan at gathering time
    uint32_t slot;             // its point of the ring
  };
  struct Watch {
    sim::Vec2 position;
    double still_since = -1.0;  // s; < 0: moving
    double next_try = 0.0;      // s: the next look for more gatherers
    std::vector<Gatherer> gatherers;
  };

  void evade(sim::World& world, std::span<const Visitor> visitors);
  void curious(sim::World& world, Teams& teams, std::span<const Visitor> visitors);
  void gather(sim::World& world, Watch& w, const AgentGrid& grid);
  void release(sim::World& world, const Teams& teams, Gatherer& g);
  bool send_away(sim::World& world, sim::GroupId group, sim::Vec2 from, sim::Vec2 visitor);
  void build_grid(const sim::World& world, const Teams& teams, std::span<const Visitor> visitors,
                  float cell);

  sim::InstallationDesc desc_;
  std::map<sim::GroupId, Evading> evading_;
  std::map<uint64_t, Watch> watches_;   // visitor's packed id -> state
  std::map<uint64_t, bool> gathering_;  // packed ids of gatherers (any visitor)
  std::unique_ptr<AgentGrid> grid_;
};

}  // namespace throng::game
