#include "throng/game/modes.hpp"

#include <string>

#include "throng/game/evacuation.hpp"
#include "throng/game/herding.hpp"
#include "throng/game/installation.hpp"

namespace throng::game {

const char* event_kind_name(GameEvent::Kind kind) {
  switch (kind) {
    case GameEvent::Kind::Score:
      return "score";
    case GameEvent::Kind::RoundStarted:
      return "round_started";
    case GameEvent::Kind::RoundEnded:
      return "round_ended";
    case GameEvent::Kind::ModeChanged:
      return "mode_changed";
    case GameEvent::Kind::ExitFlow:
      return "exit_flow";
    case GameEvent::Kind::Notice:
      return "notice";
  }
  return "unknown";
}

Modes::Modes(const sim::GameDesc& desc)
    : desc_(desc),
      zones_(std::make_unique<std::vector<sim::ZoneDesc>>(desc.herding.zones)),
      mode_(desc.mode),
      rules_(make(desc.mode)) {}
Modes::~Modes() = default;
Modes::Modes(Modes&&) noexcept = default;
Modes& Modes::operator=(Modes&&) noexcept = default;

std::unique_ptr<ModeRules> Modes::make(sim::GameMode mode) const {
  switch (mode) {
    case sim::GameMode::Installation:
      return std::make_unique<InstallationRules>(desc_.installation);
    case sim::GameMode::Herding:
      return std::make_unique<HerdingRules>(desc_.herding, *zones_);
    case sim::GameMode::Evacuation:
      return std::make_unique<EvacuationRules>(desc_.evacuation);
  }
  return std::make_unique<InstallationRules>(desc_.installation);
}

std::vector<GameEvent> Modes::update(sim::World& world, Teams& teams,
                                     std::span<const Visitor> visitors) {
  if (!entered_) {
    rules_->enter(world, teams, pending_);
    entered_ = true;
  }
  rules_->update(world, teams, visitors, pending_);
  return take_events();
}

sim::Status Modes::set_mode(sim::World& world, Teams& teams, sim::GameMode mode) {
  if (mode == mode_) return sim::Status::success();
  if (static_cast<uint32_t>(mode) >= sim::kGameModeCount)
    return sim::Status::error(sim::ErrorCode::InvalidArgument, "unknown game mode");
  if (mode == sim::GameMode::Evacuation && desc_.evacuation.exits.empty())
    return sim::Status::error(sim::ErrorCode::InvalidArgument,
                              "evacuation needs exits (game/evacuation/exits in the scene)");
  if (entered_) rules_->leave(world, teams, pending_);
  mode_ = mode;
  rules_ = make(mode);
  pending_.push_back(
      {GameEvent::Kind::ModeChanged, 0, static_cast<int32_t>(mode), sim::mode_name(mode), 0.0f});
  rules_->enter(world, teams, pending_);
  entered_ = true;
  return sim::Status::success();
}

sim::Status Modes::move_zone(const sim::World& world, std::string_view name, sim::Vec2 centre) {
  for (sim::ZoneDesc& z : *zones_) {
    if (z.name != name) continue;
    if (!sim::is_finite(centre))
      return sim::Status::error(sim::ErrorCode::InvalidArgument, "zone centre is not finite");
    const sim::Rect b = z.area.bounds();
    const sim::Vec2 now{0.5f * (b.min.x + b.max.x), 0.5f * (b.min.y + b.max.y)};
    const sim::Area moved = z.area.translated(centre - now);
    const sim::Rect mb = moved.bounds();
    const sim::Rect& sb = world.scene().bounds;
    if (mb.min.x < sb.min.x || mb.min.y < sb.min.y || mb.max.x > sb.max.x || mb.max.y > sb.max.y)
      return sim::Status::error(sim::ErrorCode::OutOfBounds,
                                "zone " + z.name + " would reach outside the scene");
    z.area = moved;
    pending_.push_back({GameEvent::Kind::Notice, 0, 0, "zone " + z.name + " moved", 0.0f});
    return sim::Status::success();
  }
  return sim::Status::error(sim::ErrorCode::NotFound, "no zone " + std::string(name));
}

void Modes::forget() {
  rules_ = make(mode_);
  entered_ = false;
  pending_.clear();
}

std::vector<GameEvent> Modes::take_events() {
  std::vector<GameEvent> out;
  out.swap(pending_);
  return out;
}

const InstallationRules* Modes::installation() const {
  return mode_ == sim::GameMode::Installation ? static_cast<const InstallationRules*>(rules_.get())
                                              : nullptr;
}
const HerdingRules* Modes::herding() const {
  return mode_ == sim::GameMode::Herding ? static_cast<const HerdingRules*>(rules_.get()) : nullptr;
}
const EvacuationRules* Modes::evacuation() const {
  return mode_ == sim::GameMode::Evacuation ? static_cast<const EvacuationRules*>(rules_.get())
                                            : nullptr;
}

}  // namespace throng::game
