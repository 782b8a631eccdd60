#pragma once
// Evacuation mode: every group heads to its nearest exit, and the flow through each exit is
// measured and reported (the research use: compare the simulated crowd with real people).
//
// Each exit has a sink plan of its own (EvacuationDesc::exit_plans, made by the scene loader).
// Every group without a leader is put on the sink plan of the exit nearest to one of its
// members (straight-line distance to the exit area; walls are not considered), when the mode
// starts and, for groups that appear later (spawned, disbanded teams), at the tick they are
// first seen. Teams keep following their leaders: tracked people and players are never sent.
// Counting: World::stats().arrived_by_goal, as differences from the start of the mode; every
// report_interval_s one ExitFlow event per exit (value: agents through it so far; rate:
// agents/s over the interval; text: the exit's goal name). When the mode is left, groups still
// on the exit plan it gave them get their old plan back.

#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "throng/game/modes.hpp"

namespace throng::game {

class EvacuationRules final : public ModeRules {
public:
  explicit EvacuationRules(const sim::EvacuationDesc& desc);

  [[nodiscard]] sim::GameMode mode() const override { return sim::GameMode::Evacuation; }
  void enter(sim::World& world, Teams& teams, std::vector<GameEvent>& out) override;
  void update(sim::World& world, Teams& teams, std::span<const Visitor> visitors,
              std::vector<GameEvent>& out) override;
  void leave(sim::World& world, Teams& teams, std::vector<GameEvent>& out) override;

  // Per exit (EvacuationDesc::exits order): agents through it since the mode started, and the
  // rate of the last report.
  [[nodiscard]] const std::vector<uint64_t>& totals() const { return totals_; }
  [[nodiscard]] const std::vector<float>& rates() const { return rates_; }
  [[nodiscard]] uint64_t total() const;

private:
  struct Sent {
    uint32_t old_plan;
    uint32_t exit_plan;
  };
  void send_groups(sim::World& world);
  void count(const sim::World& world);

  sim::EvacuationDesc desc_;
  std::vector<uint64_t> base_;    // arrived_by_goal at the start, per exit
  std::vector<uint64_t> totals_;  // per exit
  std::vector<uint64_t> at_report_;
  std::vector<float> rates_;
  double last_report_ = 0.0;
  std::map<sim::GroupId, Sent> sent_;
  std::vector<uint32_t> seen_tick_;  // per group id: the tick it was last visited (+1)
};

}  // namespace throng::game
