#include "hud_counters.hpp"

#include <algorithm>

namespace throng::client_app {

void EventInbox::push(const protocol::Event& e) {
  std::lock_guard lock(mu_);
  if (queue_.size() >= kMaxQueued) queue_.pop_front();
  queue_.push_back(e);
}

std::vector<protocol::Event> EventInbox::take() {
  std::lock_guard lock(mu_);
  std::vector<protocol::Event> out(queue_.begin(), queue_.end());
  queue_.clear();
  return out;
}

void HudCounters::frame(double now_s) {
  if (frames_since_ < 0) frames_since_ = now_s;
  ++frames_;
  const double span = now_s - frames_since_;
  if (span >= kWindowS) {
    fps_ = static_cast<float>(static_cast<double>(frames_) / span);
    frames_ = 0;
    frames_since_ = now_s;
  }
}

void HudCounters::network(double now_s, const client::ClientStats& stats,
                          std::span<const float> ages_ms) {
  if (bytes_since_ < 0 || stats.bytes < bytes_at_) {  // first call, or a counter reset
    bytes_since_ = now_s;
    bytes_at_ = stats.bytes;
  }
  const double span = now_s - bytes_since_;
  if (span >= kWindowS) {
    kbps_ = static_cast<float>(static_cast<double>(stats.bytes - bytes_at_) * 8.0 / 1000.0 / span);
    bytes_at_ = stats.bytes;
    bytes_since_ = now_s;
  }
  rtt_ms_ = static_cast<float>(stats.rtt_ms);
  if (!ages_ms.empty()) {
    double sum = 0;
    for (float a : ages_ms) sum += a;
    age_ms_ = static_cast<float>(sum / static_cast<double>(ages_ms.size()));
  }
}

void HudCounters::set_teams(std::span<const protocol::TeamInfo> teams) {
  names_.clear();
  for (const auto& t : teams) {
    if (t.id == 0) continue;
    names_.emplace_back(t.id, t.name);
    for (auto& scored : scores_) {
      if (scored.id == t.id) scored.name = t.name;
    }
  }
}

render::HudTeam& HudCounters::team(uint8_t id) {
  const auto it =
      std::find_if(scores_.begin(), scores_.end(), [id](const auto& t) { return t.id == id; });
  if (it != scores_.end()) return *it;
  render::HudTeam t;
  t.id = id;
  t.name = "team " + std::to_string(id);
  for (const auto& [known, name] : names_) {
    if (known == id) t.name = name;
  }
  scores_.push_back(t);
  return scores_.back();
}

void HudCounters::event(const protocol::Event& e) {
  using protocol::EventKind;
  std::string line;
  switch (e.kind) {
    case EventKind::ModeChange:  // a new mode starts with no scores (SPEC.md §3.5)
      mode_ = e.text.empty() ? "mode " + std::to_string(e.value) : e.text;
      line = "mode: " + mode_;
      scores_.clear();
      break;
    case EventKind::Score:
      // agent_id is the team id for this kind (SPEC.md §3.5).
      if (e.agent_id >= 1 && e.agent_id <= 255) {
        auto& t = team(static_cast<uint8_t>(e.agent_id));
        if (!e.text.empty()) t.name = e.text;
        t.score = e.value;
      }
      break;
    case EventKind::RoundStarted:  // scores count per round
      line = "round " + std::to_string(e.value) + " started";
      scores_.clear();
      break;
    case EventKind::RoundEnded:
      line = e.text.empty() ? "round ended" : "round ended: " + e.text;
      break;
    case EventKind::Notice:
      line = e.text;
      break;
    default:  // agents and tracks come and go all the time: counted, not listed
      break;
  }
  if (line.empty()) return;
  lines_.push_back(std::move(line));
  while (lines_.size() > kMaxLines) lines_.pop_front();
}

void HudCounters::fill(render::Hud& hud) const {
  hud.fps = fps_;
  hud.rtt_ms = rtt_ms_;
  hud.snapshot_age_ms = age_ms_;
  hud.kbps = kbps_;
  hud.mode = mode_;
  hud.scores = scores_;
  hud.lines.assign(lines_.begin(), lines_.end());
}

ConnectionText connection_text(client::ConnectionState state, bool ever_streamed,
                               const std::string& address, const std::string& reason) {
  using client::ConnectionState;
  const std::string again = ever_streamed ? "reconnecting\u2026" : "connecting\u2026";
  const std::string why = reason.empty() ? "" : " (" + reason + ")";
  switch (state) {
    case ConnectionState::Streaming:
      return {"streaming " + address, ""};
    case ConnectionState::Idle:
    case ConnectionState::Connecting:
    case ConnectionState::Handshaking:
      return {(ever_streamed ? "reconnecting to " : "connecting to ") + address, again};
    case ConnectionState::Backoff:
      return {"waiting to reconnect to " + address + why, again};
    case ConnectionState::Rejected:
      return {"refused by " + address + why, "refused: " + reason};
    case ConnectionState::Stopped:
      return {"disconnected from " + address + why, "disconnected"};
  }
  return {};
}

}  // namespace throng::client_app
