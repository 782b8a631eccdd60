#pragma once
// The network side of a frame: a client::Session on its own io thread, sampled once per frame
// into AgentInstances, the floor plan of the server's scene and the HUD (counters, events,
// connection state). It logs every change of connection state ("connection: ..."), which is
// also how tests and operators see a reconnect. Used by the headless and the window loops.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hud_counters.hpp"
#include "options.hpp"
#include "throng/client/session.hpp"
#include "throng/render/camera.hpp"
#include "throng/render/frame.hpp"
#include "throng/render/snapshot_file.hpp"
#include "world_frame.hpp"

namespace throng::client_app {

class LiveView {
public:
  explicit LiveView(const Options& options);  // connects (in the background)
  ~LiveView();                                // Bye + Disconnect, io thread joined
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  // Samples the world now (Session::clock_s) and refreshes agents, plan and HUD. `follow`:
  // pick and mark an agent to follow.
  void update(bool follow);
  // Every frame: the visible rectangle (interest management; not while it shows the whole
  // floor, see viewport_worth_sending) and, for players, the stick.
  void send(const render::WorldRect& visible, float move_x, float move_y);

  [[nodiscard]] const render::FloorPlan* plan() const { return plans_.plan(); }
  [[nodiscard]] std::span<const render::AgentInstance> agents() const { return agents_; }
  [[nodiscard]] const render::AgentInstance* followed() const;  // null: nobody
  // Counters, kinds, connection status and overlay; `frame_s`: this frame's time (fps).
  void fill_hud(render::Hud& hud, double frame_s);
  [[nodiscard]] bool refused() const { return state_ == client::ConnectionState::Rejected; }
  [[nodiscard]] std::string reason() const { return session_->reason(); }
  // The frame as a snapshot file; the tick is the one the interpolated world shows (the
  // newest snapshot's tick less the interpolation delay).
  [[nodiscard]] render::SnapshotFile snapshot_file() const;
  [[nodiscard]] client::ClientStats stats() const { return session_->stats(); }
  [[nodiscard]] uint64_t state_changes() const { return state_changes_; }

private:
  void note_state();

  Options options_;
  std::string address_;
  double delay_s_ = 0;  // the session's interpolation delay
  struct Io;
  std::unique_ptr<Io> io_;
  std::unique_ptr<client::Session> session_;
  EventInbox inbox_;
  HudCounters counters_;
  PlanCache plans_;
  uint32_t welcome_session_ = 0;
  bool have_welcome_ = false;
  std::vector<client::RenderAgent> sampled_;
  std::vector<render::AgentInstance> agents_;
  std::vector<float> ages_;
  uint32_t followed_id_ = protocol::kNoAgent;
  client::ConnectionState state_ = client::ConnectionState::Idle;
  bool ever_streamed_ = false;
  uint64_t state_changes_ = 0;
  bool viewport_sent_ = false;
};

}  // namespace throng::client_app
