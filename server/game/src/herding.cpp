#include "throng/game/herding.hpp"

#include <algorithm>
#include <string>

namespace throng::game {

HerdingRules::HerdingRules(const sim::HerdingDesc& desc, const std::vector<sim::ZoneDesc>& zones)
    : desc_(desc), zones_(zones) {}

void HerdingRules::enter(sim::World& world, Teams&, std::vector<GameEvent>& out) {
  round_ = 0;
  winners_.clear();
  start_round(world.time(), out);
}

void HerdingRules::leave(sim::World&, Teams&, std::vector<GameEvent>&) {
  // Nothing of the world to restore: captured agents are already back in the crowd.
  scores_.clear();
  phase_ = Phase::Over;
}

double HerdingRules::time_left(const sim::World& world) const {
  if (phase_ == Phase::Over) return 0.0;
  return std::max(0.0, phase_end_ - world.time());
}

int32_t HerdingRules::score(uint8_t team) const {
  const auto it = scores_.find(team);
  return it == scores_.end() ? 0 : it->second;
}

bool HerdingRules::may_capture(const sim::ZoneDesc& zone, uint8_t team) const {
  return zone.team == 0 || zone.team == team;
}

void HerdingRules::start_round(double now, std::vector<GameEvent>& out) {
  ++round_;
  scores_.clear();
  phase_ = Phase::Playing;
  phase_end_ = now + desc_.round_seconds;
  out.push_back({GameEvent::Kind::RoundStarted, 0, static_cast<int32_t>(round_),
                 "round " + std::to_string(round_), 0.0f});
}

void HerdingRules::end_round(double now, std::vector<GameEvent>& out) {
  // The best score wins; a tie at the top (or no score at all) is a draw.
  uint8_t winner = 0;
  int32_t best = 0;
  bool tie = false;
  for (const auto& [team, s] : scores_) {
    if (s > best) {
      winner = team, best = s, tie = false;
    } else if (s == best && s > 0) {
      tie = true;
    }
  }
  if (tie) winner = 0;
  std::string text;
  if (winner == 0) {
    text = "round " + std::to_string(round_) + ": draw";
  } else {
    text = "round " + std::to_string(round_) + ": " + team_name(winner) + " wins";
  }
  for (const auto& [team, s] : scores_) {
    text += (text.back() == ':' ? " " : ", ") + team_name(team) + " " + std::to_string(s);
  }
  out.push_back({GameEvent::Kind::RoundEnded, winner, static_cast<int32_t>(round_), text, 0.0f});
  winners_.push_back(winner);
  if (desc_.rounds != 0 && round_ >= desc_.rounds) {
    phase_ = Phase::Over;
    out.push_back({GameEvent::Kind::Notice, 0, 0, "game over", 0.0f});
    return;
  }
  phase_ = Phase::Break;
  phase_end_ = now + desc_.break_seconds;
}

void HerdingRules::update(sim::World& world, Teams& teams, std::span<const Visitor>,
                          std::vector<GameEvent>& out) {
  const double now = world.time();
  if (phase_ == Phase::Over) return;
  if (phase_ == Phase::Break) {
    if (now >= phase_end_) start_round(now, out);
    return;
  }
  // Captures, team by team in id order, members in joining order. Collected first: release
  // changes the team's member list.
  struct Capture {
    uint8_t team;
    sim::AgentId agent;
  };
  std::vector<Capture> captures;
  for (const Team& t : teams.teams()) {
    for (const sim::AgentId m : t.members) {
      const auto p = world.position(m);
      if (!p) continue;
      for (const sim::ZoneDesc& z : zones_) {
        if (may_capture(z, t.id) && z.area.contains(*p)) {
          captures.push_back({t.id, m});
          break;
        }
      }
    }
  }
  bool reached = false;
  for (const Capture& c : captures) {
    if (!teams.release(world, c.agent, desc_.captured_cooldown_s).ok()) continue;
    const int32_t s = ++scores_[c.team];
    out.push_back({GameEvent::Kind::Score, c.team, s, team_name(c.team), 0.0f});
    if (desc_.target_score > 0 && static_cast<uint32_t>(s) >= desc_.target_score) reached = true;
  }
  if (reached || now >= phase_end_) end_round(now, out);
}

}  // namespace throng::game
