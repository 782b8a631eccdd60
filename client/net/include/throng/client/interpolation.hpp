#pragma once
// Render-time world: each agent keeps its last few decoded samples (tick time, state); the
// world is drawn `delay` behind the newest server time, interpolating between the samples
// that bracket it and extrapolating from the newest one for at most `max_extrapolation` when
// packets are late. Agents arrive from any decoded part, so a lost part delays only its agents.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "throng/protocol/snapshot.hpp"

namespace throng::client {

struct RenderAgent {
  uint32_t id = 0;
  float x = 0, y = 0;    // m
  float vx = 0, vy = 0;  // m/s
  float heading = 0;     // rad
  uint8_t kind = 0, team = 0, flags = 0;
};

class Interpolator {
public:
  Interpolator(const protocol::Quantization& q, double delay_s, double max_extrapolation_s);

  // Samples for the agents of one decoded part (or whole snapshot) at server time `time_s`.
  // `removed_ids`: agents gone from the world in this part's id range.
  void push(double time_s, std::span<const protocol::AgentState> agents,
            std::span<const uint32_t> removed_ids = {});
  // Server time ↔ local time: the offset is learnt from arrivals (min filter), so `now_s` is
  // local monotonic seconds.
  void note_arrival(double server_time_s, double local_now_s);
  void sample(double local_now_s, std::vector<RenderAgent>& out) const;
  void clear();
  [[nodiscard]] size_t size() const { return agents_.size(); }

  // Added: what the learnt clock says (tests, diagnostics).
  [[nodiscard]] bool has_offset() const { return have_offset_; }
  [[nodiscard]] double offset_s() const { return offset_s_; }  // local − server
  // The server time sample(local_now_s) renders.
  [[nodiscard]] double render_time_s(double local_now_s) const;

  // An agent that no part has mentioned for this long (server time, behind the newest sample
  // of any agent) is dropped: it left the world in a snapshot this client never completed.
  static constexpr double kStaleAfterS = 1.0;

private:
  struct Sample {
    double t = 0;
    protocol::AgentState s;
  };
  struct Track {
    Sample samples[4];
    uint8_t count = 0;  // valid samples, newest last
  };
  void insert(Track& track, double time_s, const protocol::AgentState& state);
  void drop_stale();
  [[nodiscard]] RenderAgent render(const Track& track, double t) const;

  protocol::Quantization q_;
  double delay_s_, max_extrapolation_s_;
  double offset_s_ = 0;  // local − server
  bool have_offset_ = false;
  double last_arrival_local_s_ = 0;
  double newest_s_ = 0;  // newest sample time pushed
  bool have_newest_ = false;
  double last_sweep_s_ = 0;
  std::unordered_map<uint32_t, Track> agents_;
};

}  // namespace throng::client
