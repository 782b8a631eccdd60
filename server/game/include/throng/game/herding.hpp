#pragma once
// Herding mode: teams race to bring teammates into capture zones.
//
// A teammate (a virtual member of a team, not the leader) inside a zone its team may capture
// in (zone.team 0: any team; else only that team) scores one point for its team and is
// released into the crowd (Teams::release, with captured_cooldown_s before it can be
// recruited again); it walks off on the crowd plan, and the team recruits again (a leader
// gathers free agents by walking near them: recruit_radius, every reform_delay_s).
//
// Rounds last round_seconds, or until a team reaches target_score (when > 0); break_seconds
// pass between rounds; `rounds` rounds are played (0: forever). Scores are per round.
//
//   enter ─► Playing ──(time up | target reached)──► RoundEnded ─► Break ──► Playing ...
//                                                           └─(last round)─► Over
//
// Events: RoundStarted (value: round), Score (team, value: new score), RoundEnded (team:
// winner, 0 for a draw; value: round; text: who won and the scores).

#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "throng/game/modes.hpp"

namespace throng::game {

class HerdingRules final : public ModeRules {
public:
  enum class Phase : uint8_t { Playing, Break, Over };

  // zones: the zones as they are now (Modes keeps them, move_zone moves them).
  HerdingRules(const sim::HerdingDesc& desc, const std::vector<sim::ZoneDesc>& zones);

  [[nodiscard]] sim::GameMode mode() const override { return sim::GameMode::Herding; }
  void enter(sim::World& world, Teams& teams, std::vector<GameEvent>& out) override;
  void update(sim::World& world, Teams& teams, std::span<const Visitor> visitors,
              std::vector<GameEvent>& out) override;
  void leave(sim::World& world, Teams& teams, std::vector<GameEvent>& out) override;

  [[nodiscard]] Phase phase() const { return phase_; }
  [[nodiscard]] uint32_t round() const { return round_; }  // 1-based; 0 before the first
  // Seconds left in the round (Playing) or the break (Break); 0 when Over.
  [[nodiscard]] double time_left(const sim::World& world) const;
  [[nodiscard]] int32_t score(uint8_t team) const;
  [[nodiscard]] const std::map<uint8_t, int32_t>& scores() const { return scores_; }
  // Winner of each round played (0: a draw), in order.
  [[nodiscard]] const std::vector<uint8_t>& winners() const { return winners_; }

private:
  void start_round(double now, std::vector<GameEvent>& out);
  void end_round(double now, std::vector<GameEvent>& out);
  [[nodiscard]] bool may_capture(const sim::ZoneDesc& zone, uint8_t team) const;

  sim::HerdingDesc desc_;
  const std::vector<sim::ZoneDesc>& zones_;
  Phase phase_ = Phase::Break;
  uint32_t round_ = 0;
  double phase_end_ = 0.0;
  std::map<uint8_t, int32_t> scores_;
  std::vector<uint8_t> winners_;
};

}  // namespace throng::game
