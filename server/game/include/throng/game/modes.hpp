#pragma once
// Game modes: the rule set the scene chose (GameDesc::mode), switchable at run time. Each mode
// is a small rule set stepped once per tick with the world, the teams and the visitors; it
// steers agents only through the World's group API (set_group_target, set_group_plan,
// leave_group, join_group) and undoes its changes when it is left.
//
//   installation.hpp  the crowd wanders and reacts to visitors (evade / curious)
//   herding.hpp       teams race to bring teammates into capture zones: scores, rounds
//   evacuation.hpp    every group heads to its nearest exit; flow per exit is reported
//
// Per tick, on the simulation thread: fusion → Teams::update → Modes::update → World::step.

#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "throng/game/events.hpp"
#include "throng/game/teams.hpp"
#include "throng/sim/game_desc.hpp"
#include "throng/sim/status.hpp"
#include "throng/sim/world.hpp"

namespace throng::game {

class EvacuationRules;
class HerdingRules;
class InstallationRules;

// One mode's rules. enter() and leave() bracket its life; leave() restores what it changed.
class ModeRules {
public:
  virtual ~ModeRules() = default;
  [[nodiscard]] virtual sim::GameMode mode() const = 0;
  virtual void enter(sim::World& world, Teams& teams, std::vector<GameEvent>& out) = 0;
  virtual void update(sim::World& world, Teams& teams, std::span<const Visitor> visitors,
                      std::vector<GameEvent>& out) = 0;
  virtual void leave(sim::World& world, Teams& teams, std::vector<GameEvent>& out) = 0;
};

class Modes {
public:
  // The scene's game section; the mode starts at the first update().
  explicit Modes(const sim::GameDesc& desc);
  ~Modes();
  Modes(Modes&&) noexcept;
  Modes& operator=(Modes&&) noexcept;

  // Once per tick before World::step(). Visitors in any order (sorted by agent slot inside).
  // Returns the events of this tick, those of set_mode and move_zone calls since the last
  // update included, in the order they happened.
  std::vector<GameEvent> update(sim::World& world, Teams& teams, std::span<const Visitor> visitors);

  // Leaves the current mode (restoring the plans it changed) and enters `mode`: a
  // ModeChanged event. Same mode: nothing happens. InvalidArgument: evacuation in a scene
  // without exits.
  sim::Status set_mode(sim::World& world, Teams& teams, sim::GameMode mode);
  [[nodiscard]] sim::GameMode mode() const { return mode_; }

  // Moves a herding zone so that its centre is `centre` (it keeps its shape). NotFound: no
  // zone of that name; OutOfBounds: the moved zone would reach outside the scene.
  sim::Status move_zone(const sim::World& world, std::string_view name, sim::Vec2 centre);
  [[nodiscard]] std::span<const sim::ZoneDesc> zones() const { return *zones_; }

  // The world was rebuilt: drop every record of agents and groups (nothing is restored); the
  // current mode starts afresh at the next update.
  void forget();

  // Events of set_mode/move_zone not yet returned by update().
  std::vector<GameEvent> take_events();

  // The running mode's rules, when it is that mode (for status lines, tests, the director).
  [[nodiscard]] const InstallationRules* installation() const;
  [[nodiscard]] const HerdingRules* herding() const;
  [[nodiscard]] const EvacuationRules* evacuation() const;

private:
  std::unique_ptr<ModeRules> make(sim::GameMode mode) const;

  sim::GameDesc desc_;
  // Herding zones as moved at run time; on the heap so HerdingRules' reference survives a move.
  std::unique_ptr<std::vector<sim::ZoneDesc>> zones_;
  sim::GameMode mode_;
  std::unique_ptr<ModeRules> rules_;
  bool entered_ = false;
  std::vector<GameEvent> pending_;
};

}  // namespace throng::game
