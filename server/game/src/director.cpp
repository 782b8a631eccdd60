// The director: commands, fusion, teams, game rules and the world's step, in that order, on
// the simulation thread (director.hpp).

#include "throng/game/director.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <type_traits>
#include <variant>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "geometry.hpp"
#include "throng/game/evacuation.hpp"
#include "throng/game/herding.hpp"
#include "throng/protocol/operator_names.hpp"
#include "throng/scene/scene_loader.hpp"

namespace throng::game {

namespace {

using protocol::OperatorOp;
using sim::Vec2;

constexpr int32_t kMaxSpawnPerCommand = 1000;
constexpr size_t kMaxOperatorWorld = 1'000'000;  // operators' spawns stop at this many agents
constexpr float kBoundsInset = 0.05f;            // m: spawns stay inside the bounds
constexpr float kSpawnDensity = 2.0f;            // agents per m² of a default spawn disc
constexpr float kMaxAreaRadius = 100.0f;         // m: operator discs at most this large

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

std::optional<sim::GameMode> mode_from(const protocol::OperatorCommand& c) {
  if (!c.text.empty()) {
    for (uint32_t m = 0; m < sim::kGameModeCount; ++m) {
      if (c.text == sim::mode_name(static_cast<sim::GameMode>(m))) {
        return static_cast<sim::GameMode>(m);
      }
    }
    return std::nullopt;
  }
  if (c.arg < 0 || static_cast<uint32_t>(c.arg) >= sim::kGameModeCount) return std::nullopt;
  return static_cast<sim::GameMode>(c.arg);
}

}  // namespace

sim::Result<std::unique_ptr<Director>> Director::create(const sim::SceneDesc& scene,
                                                        const DirectorOptions& options) {
  auto world = sim::World::create(scene, sim::WorldOptions{options.threads, options.sim_backend});
  if (!world) return world.error();
  return std::unique_ptr<Director>(new Director(scene, std::move(*world), options));
}

Director::Director(const sim::SceneDesc& scene, sim::World world, const DirectorOptions& options)
    : scene_(scene),
      options_(options),
      world_(std::move(world)),
      bridge_(std::make_unique<net::WorldBridge>(world_)),
      fusion_(scene_.fusion, scene_),
      teams_(scene_.game.teams),
      modes_(scene_.game),
      players_(scene_.game.players, scene_) {
  // Ghosts walk as virtual agents but are people: never recruited, never steered by the game.
  teams_.set_excluded([this](sim::AgentId a) { return fusion_.is_person(a); });
}

void Director::event(protocol::EventKind kind, sim::AgentId agent, int32_t value,
                     std::string text) {
  protocol::Event e;
  e.kind = kind;
  e.tick = bridge_->wire_tick();
  e.agent_id = agent.valid() ? bridge_->wire_id(agent) : 0;
  e.value = value;
  e.text = std::move(text);
  outbox_.events.push_back(std::move(e));
}

void Director::tick(const std::vector<net::Command>& commands, const fusion::TickTracks& tracks) {
  ++ticks_;
  for (const net::Command& c : commands) apply(c);
  if (paused_) {
    bridge_->paused_tick();
    bridge_->assign_ids();
    return;
  }
  players_.step(world_);
  fusion_.update(world_, tracks);
  on_people_events();
  teams_.update(world_);
  std::vector<Visitor> visitors;
  visitors.reserve(fusion_.people().size());
  for (const fusion::Person& p : fusion_.people()) {
    visitors.push_back(Visitor{p.agent, p.position, p.velocity, p.ghost});
  }
  on_game_events(modes_.update(world_, teams_, visitors));
  world_.step();
  // Wire ids are handed out here, every tick in array order, not when a snapshot first asks:
  // then they depend on the inputs only, and an operator's command naming one replays.
  bridge_->assign_ids();
}

void Director::apply(const net::Command& command) {
  std::visit(Overloaded{
                 [&](const net::PlayerJoined& c) { join(c.session); },
                 [&](const net::PlayerLeft& c) { leave(c.session); },
                 [&](const net::PlayerInput& c) { players_.set_input(c.session, c.input); },
                 [&](const net::OperatorRequest& c) {
                   // The cameras' command: the server answered it where the cameras are. It
                   // comes here only because it is recorded with the others, and changes
                   // nothing in the world.
                   if (c.command.op == OperatorOp::RelearnBackground) return;
                   outbox_.results.emplace_back(c.session, operate(c.session, c.command));
                 },
                 [&](const net::TracksReceived&) {},  // the caller turned them into tracks
             },
             command);
}

void Director::join(uint32_t session) {
  if (std::find(sessions_.begin(), sessions_.end(), session) != sessions_.end()) return;
  auto leader = players_.join(world_, session);
  if (!leader) {
    spdlog::warn("player {}: no leader ({})", session, leader.error().message);
    return;
  }
  sessions_.push_back(session);
  if (auto team = teams_.add_leader(world_, *leader); !team) {
    spdlog::warn("player {}: no team ({})", session, team.error().message);
  }
  outbox_.leaders.emplace_back(session, bridge_->wire_id(*leader));
}

void Director::leave(uint32_t session) {
  const auto it = std::find(sessions_.begin(), sessions_.end(), session);
  if (it == sessions_.end()) return;
  sessions_.erase(it);
  if (const auto leader = players_.leader(session)) teams_.remove_leader(world_, *leader);
  players_.leave(world_, session);
}

void Director::on_people_events() {
  for (const fusion::PersonEvent& e : fusion_.take_events()) {
    switch (e.kind) {
      case fusion::PersonEvent::Kind::Appeared:
        if (auto team = teams_.add_leader(world_, e.agent); !team) {
          spdlog::debug("person {}: no team ({})", e.person, team.error().message);
        }
        event(protocol::EventKind::TrackAppeared, e.agent, static_cast<int32_t>(e.person), {});
        break;
      case fusion::PersonEvent::Kind::Ghosted:
        event(protocol::EventKind::Ghost, e.agent, static_cast<int32_t>(e.person), {});
        break;
      case fusion::PersonEvent::Kind::Returned:
        (void)teams_.add_leader(world_, e.agent);  // cancels a pending disband, if any
        event(protocol::EventKind::TrackAppeared, e.agent, static_cast<int32_t>(e.person),
              "returned");
        break;
      case fusion::PersonEvent::Kind::Removed:
        teams_.remove_leader(world_, e.agent);
        event(protocol::EventKind::TrackLost, e.agent, static_cast<int32_t>(e.person), {});
        break;
    }
  }
}

void Director::on_game_events(std::vector<GameEvent> events) {
  for (GameEvent& g : events) {
    switch (g.kind) {
      case GameEvent::Kind::Score:
        event(protocol::EventKind::Score, {}, g.value, team_name(g.team));
        outbox_.events.back().agent_id = g.team;  // the team travels in agent_id for Score
        break;
      case GameEvent::Kind::RoundStarted:
        event(protocol::EventKind::RoundStarted, {}, g.value, std::move(g.text));
        break;
      case GameEvent::Kind::RoundEnded:
        event(protocol::EventKind::RoundEnded, {}, g.team, std::move(g.text));
        break;
      case GameEvent::Kind::ModeChanged:
        event(protocol::EventKind::ModeChange, {}, g.value, std::move(g.text));
        break;
      case GameEvent::Kind::ExitFlow:
        event(protocol::EventKind::ExitFlow, {}, g.value, std::move(g.text));
        break;
      case GameEvent::Kind::Notice:
        event(protocol::EventKind::Notice, {}, g.value, std::move(g.text));
        break;
    }
  }
}

protocol::OperatorResult Director::operate(uint32_t session, const protocol::OperatorCommand& c) {
  protocol::OperatorResult r;
  r.request_id = c.request_id;
  const auto done = [&](bool ok, std::string message) {
    r.ok = ok;
    r.message = std::move(message);
    // Every operator command is logged with its outcome: the show's audit trail.
    spdlog::info("operator {} request {}: {} -> {}: {}", session, c.request_id,
                 protocol::operator_op_name(c.op), ok ? "done" : "refused", r.message);
    return r;
  };
  const auto disc_ok = [&](Vec2 at, float radius) {
    return sim::is_finite(at) && scene_.bounds.contains(at) && std::isfinite(radius) &&
           radius >= 0.0f && radius <= kMaxAreaRadius;
  };
  switch (c.op) {
    case OperatorOp::Pause:
      if (paused_) return done(false, "already paused");
      paused_ = true;
      return done(true, "paused");
    case OperatorOp::Resume:
      if (!paused_) return done(false, "not paused");
      paused_ = false;
      return done(true, "resumed");
    case OperatorOp::Reset: {
      const protocol::OperatorResult reset = reset_world(c.request_id);
      return done(reset.ok, reset.message);
    }
    case OperatorOp::SetMode: {
      const auto mode = mode_from(c);
      if (!mode) {
        return done(false, "no mode " + (c.text.empty() ? std::to_string(c.arg) : c.text) +
                               "; modes are installation, herding, evacuation");
      }
      if (sim::Status st = modes_.set_mode(world_, teams_, *mode); !st.ok()) {
        return done(false, st.message);
      }
      on_game_events(modes_.take_events());
      return done(true, std::string("mode ") + sim::mode_name(*mode));
    }
    case OperatorOp::SpawnAgents: {
      if (c.arg < 1 || c.arg > kMaxSpawnPerCommand) {
        return done(false, "spawn count must be 1.." + std::to_string(kMaxSpawnPerCommand));
      }
      if (world_.size() + static_cast<size_t>(c.arg) > kMaxOperatorWorld) {
        return done(false,
                    "the world would exceed " + std::to_string(kMaxOperatorWorld) + " agents");
      }
      const Vec2 at{c.x, c.y};
      if (!disc_ok(at, c.radius)) return done(false, "spawn area outside the scene");
      // Default: a disc that holds them at about two agents per square metre.
      const float radius =
          c.radius > 0.0f
              ? c.radius
              : std::sqrt(static_cast<float>(c.arg) / kSpawnDensity / std::numbers::pi_v<float>);
      const uint32_t plan = teams_.crowd_plan(world_);
      const uint64_t seed = mix64(c.request_id) ^ world_.tick();
      int32_t spawned = 0;
      for (int32_t k = 0; k < c.arg; ++k) {
        const uint64_t h = mix64(seed + static_cast<uint64_t>(k));
        const float rr = radius * std::sqrt(unit_float(h));
        const float angle = 2.0f * std::numbers::pi_v<float> * unit_float(mix64(h));
        sim::AgentSpawn s;
        s.position =
            clamp_into(scene_.bounds, {at.x + rr * std::cos(angle), at.y + rr * std::sin(angle)},
                       kBoundsInset);
        s.plan = plan;
        if (world_.spawn(s)) ++spawned;
      }
      if (spawned == 0) return done(false, "no agent could be spawned there");
      return done(true, "spawned " + std::to_string(spawned) + " agents");
    }
    case OperatorOp::DespawnAgent: {
      const auto wire = static_cast<uint32_t>(c.arg);
      const auto agent = bridge_->agent_of(wire);
      if (!agent) return done(false, "no agent " + std::to_string(wire));
      if (fusion_.is_person(*agent))
        return done(false, "agent " + std::to_string(wire) + " is a tracked person");
      if (players_.is_player_leader(*agent))
        return done(false, "agent " + std::to_string(wire) + " is a player's leader");
      (void)world_.despawn(*agent);
      return done(true, "despawned agent " + std::to_string(wire));
    }
    case OperatorOp::DespawnArea: {
      const Vec2 at{c.x, c.y};
      if (!disc_ok(at, c.radius) || c.radius <= 0.0f) {
        return done(false, "despawn area must be a disc of radius 0.." +
                               std::to_string(static_cast<int>(kMaxAreaRadius)) +
                               " m centred inside the scene");
      }
      // Virtual agents only: people and players' leaders are not the operator's to remove.
      std::vector<sim::AgentId> doomed;
      const auto px = world_.pos_x(), py = world_.pos_y();
      const auto kinds = world_.kinds();
      const float r2 = c.radius * c.radius;
      for (size_t i = 0; i < world_.size(); ++i) {
        if (kinds[i] != sim::AgentKind::Virtual) continue;
        if (sim::dist2({px[i], py[i]}, at) > r2) continue;
        const sim::AgentId id = world_.id_at(i);
        if (!fusion_.is_person(id)) doomed.push_back(id);
      }
      for (const sim::AgentId id : doomed) (void)world_.despawn(id);
      return done(true, "despawned " + std::to_string(doomed.size()) + " agents");
    }
    case OperatorOp::SetForceParam: {
      sim::ForceParams params = world_.force_params();
      if (sim::Status st = scene::set_force_param(params, c.text, c.value); !st.ok()) {
        return done(false, st.message);
      }
      if (sim::Status st = world_.set_force_params(params); !st.ok())
        return done(false, st.message);
      return done(true, c.text + " = " + std::to_string(c.value));
    }
    case OperatorOp::MoveZone: {
      if (sim::Status st = modes_.move_zone(world_, c.text, {c.x, c.y}); !st.ok()) {
        return done(false, st.message);
      }
      on_game_events(modes_.take_events());
      return done(true, "zone " + c.text + " moved");
    }
    case OperatorOp::KickClient:
      return done(false, "kicking is the network layer's job");  // net::Server handles it
    case OperatorOp::RelearnBackground:
      return done(false, "relearning is the cameras' job");  // apply() never gets here
  }
  return done(false, "unknown operator command");
}

protocol::OperatorResult Director::reset_world(uint32_t request_id) {
  protocol::OperatorResult r;
  r.request_id = request_id;
  auto fresh =
      sim::World::create(scene_, sim::WorldOptions{options_.threads, options_.sim_backend});
  if (!fresh) {
    r.message = "reset failed: " + fresh.error().message;
    return r;
  }
  const uint64_t before = world_.tick();
  // A client sends its stick when it changes: keep it, or the player would stand still.
  std::vector<std::pair<uint32_t, protocol::ClientInput>> inputs;
  for (const uint32_t s : sessions_) inputs.emplace_back(s, players_.input(s));
  world_ = std::move(*fresh);
  bridge_->world_rebuilt(before);
  fusion_.forget();
  teams_.forget();
  modes_.forget();
  players_.forget();
  ++resets_;
  // Connected players keep playing: each gets a new leader in the new world.
  const std::vector<uint32_t> sessions = std::move(sessions_);
  sessions_.clear();
  for (const uint32_t s : sessions) join(s);
  for (const auto& [s, in] : inputs) players_.set_input(s, in);
  event(protocol::EventKind::Notice, {}, 0, "world reset");
  r.ok = true;
  r.message = "world reset (" + std::to_string(world_.size()) + " agents)";
  return r;
}

protocol::ViewPtr Director::snapshot() {
  net::Labels labels;
  for (const Team& t : teams_.teams()) {
    if (t.group != sim::kNoGroup) labels.group_teams.emplace(t.group, t.id);
  }
  for (const uint32_t s : sessions_) {
    if (const auto leader = players_.leader(s)) labels.players.insert(leader->packed());
  }
  for (const fusion::Person& p : fusion_.people()) {
    if (p.ghost) labels.ghosts.insert(p.agent.packed());
  }
  return bridge_->snapshot(labels);
}

Outbox Director::take_outbox() {
  Outbox out = std::move(outbox_);
  outbox_.clear();
  return out;
}

Director::Census Director::census() const {
  // One pass over the kinds: the server asks every tick (metrics).
  std::array<size_t, 3> by_kind{};
  for (const sim::AgentKind k : world_.kinds()) ++by_kind[static_cast<size_t>(k)];
  Census c;
  c.ghosts = fusion_.ghost_count();
  c.tracked = by_kind[static_cast<size_t>(sim::AgentKind::Tracked)];
  c.remote = by_kind[static_cast<size_t>(sim::AgentKind::Remote)];
  const size_t virt = by_kind[static_cast<size_t>(sim::AgentKind::Virtual)];
  c.virtual_agents = virt >= c.ghosts ? virt - c.ghosts : 0;  // ghosts walk as virtual agents
  return c;
}

std::string Director::mode_status() const {
  std::string out = std::string("mode ") + sim::mode_name(modes_.mode());
  if (const HerdingRules* h = modes_.herding()) {
    out += fmt::format(", round {}, {:.0f} s left, scores", h->round(), h->time_left(world_));
    if (h->scores().empty()) out += " none";
    for (const auto& [team, score] : h->scores()) out += fmt::format(" {}:{}", team, score);
  } else if (const EvacuationRules* e = modes_.evacuation()) {
    out += fmt::format(", {} out", e->total());
  }
  out += fmt::format(", teams {}", teams_.teams().size());
  return out;
}

std::string Director::mode_summary() const {
  std::string out = std::string("mode ") + sim::mode_name(modes_.mode());
  if (const HerdingRules* h = modes_.herding()) {
    out += fmt::format(", {} rounds won by", h->winners().size());
    if (h->winners().empty()) out += " nobody yet";
    for (const uint8_t w : h->winners()) {
      out += ' ';
      out += w == 0 ? std::string("draw") : team_name(w);
    }
  } else if (const EvacuationRules* e = modes_.evacuation()) {
    out += fmt::format(", {} agents out:", e->total());
    const auto& exits = scene_.game.evacuation.exits;
    for (size_t k = 0; k < exits.size() && k < e->totals().size(); ++k) {
      out += fmt::format(" {} {}", scene_.goals[exits[k]].name, e->totals()[k]);
    }
  }
  return out;
}

protocol::SceneInfo Director::scene_info() const {
  protocol::SceneInfo info = net::describe_scene(scene_);
  // Capture zones after the goals, marked by their prefix, so a client can draw them apart.
  for (const sim::ZoneDesc& z : modes_.zones()) {
    const sim::Rect r = z.area.bounds();
    info.zones.push_back(
        {std::string(kCaptureZonePrefix) + z.name, r.min.x, r.min.y, r.max.x, r.max.y});
  }
  // Every team id a leader can get, with the fixed palette: clients name and paint teams
  // alike without asking (team ids travel in each agent's state).
  for (unsigned id = 1; id <= 255; ++id) {
    const auto t = static_cast<uint8_t>(id);
    info.teams.push_back({t, team_name(t), team_color(t)});
  }
  return info;
}

}  // namespace throng::game
