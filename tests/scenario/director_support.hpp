#pragma once
// Shared by the director scenario tests: the show driven only through Director::tick(commands,
// tracks), as throng-server drives it, with everything the outbox said kept in order, a
// scripted camera publishing track sets that age between publications, and small helpers to
// read the wire snapshot.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "support/scene_builder.hpp"
#include "throng/game/director.hpp"

namespace throng::test {

using sim::AgentId;

inline float dist(Vec2 a, Vec2 b) {
  return sim::length(a - b);
}

// The director plus a record of what it told the clients.
struct Show {
  std::unique_ptr<game::Director> director;
  std::vector<protocol::Event> events;                                 // every event, in order
  std::vector<std::pair<uint32_t, protocol::OperatorResult>> results;  // every result, in order
  std::vector<std::pair<uint32_t, uint32_t>> leaders;                  // session -> wire id
  game::Outbox last;                                                   // the last tick's outbox

  explicit Show(const SceneDesc& scene, unsigned threads = 1) {
    auto d = game::Director::create(scene, {threads});
    EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
    if (d.ok()) director = std::move(*d);
  }
  game::Director& d() { return *director; }

  void tick(const std::vector<net::Command>& commands = {}, const fusion::TickTracks& tracks = {}) {
    director->tick(commands, tracks);
    last = director->take_outbox();
    events.insert(events.end(), last.events.begin(), last.events.end());
    results.insert(results.end(), last.results.begin(), last.results.end());
    leaders.insert(leaders.end(), last.leaders.begin(), last.leaders.end());
  }
};

// A camera that captures a set every `period` ticks while it works: set() is the newest set
// as the server hands it to the director at `tick` (same sequence, growing age, until the
// next publish). A failed camera stops publishing.
struct Camera {
  std::string name;
  double dt;
  uint32_t sequence = 0;
  uint64_t captured_tick = 0;
  std::vector<fusion::TrackObs> tracks;

  Camera(std::string n, double tick_dt) : name(std::move(n)), dt(tick_dt) {}

  void publish(uint64_t tick, std::vector<fusion::TrackObs> t) {
    ++sequence;
    captured_tick = tick;
    tracks = std::move(t);
  }
  [[nodiscard]] fusion::TickTracks at(uint64_t tick) const {
    if (sequence == 0) return {};
    return fusion::TickTracks{
        {fusion::TrackSet{name, sequence, static_cast<double>(tick - captured_tick) * dt, tracks}}};
  }
};

inline fusion::TrackObs track(uint32_t id, Vec2 p, Vec2 v = {0, 0}) {
  return fusion::TrackObs{id, fusion::TrackState::Confirmed, p.x, p.y, v.x, v.y};
}

inline const protocol::AgentState* on_wire(const protocol::View& v, uint32_t wire) {
  const auto it =
      std::lower_bound(v.agents.begin(), v.agents.end(), wire,
                       [](const protocol::AgentState& a, uint32_t w) { return a.id < w; });
  return it != v.agents.end() && it->id == wire ? &*it : nullptr;
}

inline size_t wire_team_size(const protocol::View& v, uint8_t team) {
  return static_cast<size_t>(
      std::count_if(v.agents.begin(), v.agents.end(),
                    [&](const protocol::AgentState& a) { return a.team == team; }));
}

// A stick pointing from `from` to `to` at `fraction` of the player's top speed (less when
// close, so the leader settles instead of overshooting).
inline protocol::ClientInput stick_towards(Vec2 from, Vec2 to, float fraction) {
  const Vec2 d = to - from;
  const float l = sim::length(d);
  if (l < 0.05f) return {};
  const float f = std::min(fraction, 0.5f * l);
  return protocol::ClientInput{static_cast<int16_t>(std::lround(d.x / l * f * 32767.0f)),
                               static_cast<int16_t>(std::lround(d.y / l * f * 32767.0f)), 0};
}

inline protocol::OperatorCommand op(uint32_t request, protocol::OperatorOp o, int32_t arg = 0,
                                    Vec2 at = {0, 0}, float radius = 0, float value = 0,
                                    std::string text = {}) {
  protocol::OperatorCommand c;
  c.request_id = request;
  c.op = o;
  c.arg = arg;
  c.x = at.x;
  c.y = at.y;
  c.radius = radius;
  c.value = value;
  c.text = std::move(text);
  return c;
}

inline size_t count_kind(const std::vector<protocol::Event>& events, protocol::EventKind k) {
  return static_cast<size_t>(std::count_if(events.begin(), events.end(),
                                           [&](const protocol::Event& e) { return e.kind == k; }));
}

}  // namespace throng::test
