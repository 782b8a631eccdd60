#pragma once
// The HUD's numbers, measured by the client: frames per second, received kbit/s, RTT and
// snapshot age from the session's stats, the game mode and team scores from the server's
// events, and a few recent event lines. Pure (time is passed in); the session's events arrive
// on its io thread, so they go through an EventInbox and are applied on the render thread.

#include <cstdint>
#include <deque>
#include <mutex>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "throng/client/session.hpp"
#include "throng/protocol/control.hpp"
#include "throng/render/frame.hpp"

namespace throng::client_app {

// Events handed from the io thread (Session::on_event) to the render thread. Bounded: a
// render thread that stalls loses the oldest events, never memory.
class EventInbox {
public:
  static constexpr size_t kMaxQueued = 1024;
  void push(const protocol::Event& e);  // [any thread]
  std::vector<protocol::Event> take();  // [any thread]

private:
  std::mutex mu_;
  std::deque<protocol::Event> queue_;
};

class HudCounters {
public:
  static constexpr double kWindowS = 1.0;  // fps and kbit/s are averaged over this
  static constexpr size_t kMaxLines = 5;

  void frame(double now_s);  // one frame drawn at now_s
  // The session's counters at now_s; `ages_ms`: snapshot ages received since the last call.
  void network(double now_s, const client::ClientStats& stats, std::span<const float> ages_ms);
  // The scene's teams (from Welcome): the names scores are shown with. The scene lists its
  // whole palette (dozens of teams), so only teams that have scored appear on the HUD.
  void set_teams(std::span<const protocol::TeamInfo> teams);
  void event(const protocol::Event& e);

  [[nodiscard]] float fps() const { return fps_; }
  [[nodiscard]] float kbps() const { return kbps_; }
  [[nodiscard]] const std::string& mode() const { return mode_; }
  [[nodiscard]] const std::vector<render::HudTeam>& scores() const { return scores_; }
  // Writes fps, RTT, age, kbit/s, mode, scores and lines (not the agent counts or status).
  void fill(render::Hud& hud) const;

private:
  render::HudTeam& team(uint8_t id);

  // fps
  double frames_since_ = -1;
  uint64_t frames_ = 0;
  float fps_ = 0;
  // kbit/s
  double bytes_since_ = -1;
  uint64_t bytes_at_ = 0;
  float kbps_ = 0;
  float rtt_ms_ = 0;
  float age_ms_ = 0;
  std::string mode_;
  std::vector<render::HudTeam> scores_;  // in the order they first scored
  std::vector<std::pair<uint8_t, std::string>> names_;
  std::deque<std::string> lines_;
};

// The status line and the overlay for a connection state. "streaming HOST:PORT"; while not
// streaming the overlay says so ("connecting…" before the first stream, "reconnecting…"
// after one, the refusal's reason when refused).
struct ConnectionText {
  std::string status;
  std::string overlay;
};
ConnectionText connection_text(client::ConnectionState state, bool ever_streamed,
                               const std::string& address, const std::string& reason);

}  // namespace throng::client_app
