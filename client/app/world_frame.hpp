#pragma once
// From what the network library holds to what the renderer draws: the floor plan from the
// Welcome's SceneInfo, one AgentInstance per interpolated agent with this client's marks (own
// leader, followed agent), the HUD's agent counts, and the player's stick as a ClientInput.
// Pure functions: no session, no GL; unit-tested in tests/unit/client_app_frame_test.cpp.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "throng/client/interpolation.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/render/frame.hpp"

namespace throng::client_app {

render::FloorPlan floor_plan(const protocol::SceneInfo& scene);

// The plan of the newest Welcome, rebuilt only when the scene changes (a reconnect to another
// server), so the renderer's pointer stays valid from frame to frame.
class PlanCache {
public:
  // Null until a Welcome has been seen; afterwards the last scene's plan, also while
  // reconnecting (the floor stays on screen under the overlay).
  const render::FloorPlan* update(const std::optional<protocol::Welcome>& welcome);
  [[nodiscard]] const render::FloorPlan* plan() const { return have_ ? &plan_ : nullptr; }

private:
  bool have_ = false;
  protocol::SceneInfo scene_;
  render::FloorPlan plan_;
};

struct Marks {
  uint32_t own_leader = protocol::kNoAgent;  // Session::leader_id()
  uint32_t followed = protocol::kNoAgent;    // the camera's target
};

// One instance per agent, in the same order, with kMarkOwnLeader / kMarkFollowed set.
void build_instances(std::span<const client::RenderAgent> agents, const Marks& marks,
                     std::vector<render::AgentInstance>& out);

// The HUD's counts: virtual, tracked (not ghosts), ghosts (tracked with kAgentGhost), remote;
// people = tracked + ghosts.
void count_kinds(std::span<const render::AgentInstance> agents, render::Hud& hud);

// Whom the camera follows: the own leader when it is in the world; else `previous` while it
// stays; else the tracked leader with the lowest id (a person the camera sees before a ghost),
// else a remote player's leader; kNoAgent when there is none.
uint32_t choose_followed(std::span<const client::RenderAgent> agents, uint32_t own_leader,
                         uint32_t previous);

// The agent with `id`, or null.
const render::AgentInstance* find_instance(std::span<const render::AgentInstance> agents,
                                           uint32_t id);

// Whether to send `visible` as the viewport. A viewport makes the server encode a view of
// this client's own every snapshot instead of sharing the one everybody without a viewport
// gets, so a view that shows the whole floor (the fitted camera, as headless recordings use)
// is not sent: it would cull nothing. Once one has been sent it is sent every frame (a
// session cannot take its viewport back), also when zoomed out again. False for a
// non-finite or empty rectangle, and while the plan is unknown.
bool viewport_worth_sending(const protocol::Viewport& visible, const render::FloorPlan* plan,
                            bool sent_before);

// A stick (-1..1 each, +y north) as the wire's input: clamped to length 1, × 32767.
protocol::ClientInput to_client_input(float move_x, float move_y);

}  // namespace throng::client_app
