#pragma once
// Shared by the fusion tests: a small walled floor, and scripted cameras that publish track
// sets at their own rate while the world ticks at its own (vision and simulation asynchronous).

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "support/scene_builder.hpp"
#include "throng/fusion/fusion.hpp"
#include "throng/sim/world.hpp"

namespace throng::test {

using fusion::Fusion;
using fusion::PersonEvent;
using fusion::TickTracks;
using fusion::TrackObs;
using fusion::TrackSet;
using fusion::TrackState;
using sim::AgentId;
using sim::AgentKind;
using sim::length;
using sim::World;

// A 20 m x 12 m walled floor, no virtual crowd unless a test adds one.
inline SceneDesc fusion_scene() {
  return walled_scene("fusion", {{0, 0}, {20, 12}});
}

inline World make_world(const SceneDesc& s, unsigned threads = 1) {
  auto w = World::create(s, {threads});
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  return std::move(*w);
}

inline TrackObs track(uint32_t id, Vec2 p, Vec2 v = {0, 0},
                      TrackState state = TrackState::Confirmed) {
  return TrackObs{id, state, p.x, p.y, v.x, v.y};
}

// A camera that captures a set every `period` ticks. publish() starts a new set captured at
// the current tick; set() is the newest set as the caller of Fusion::update sees it now (its
// age grows until the next publish). A failed camera simply stops publishing.
struct ScriptedCamera {
  std::string name;
  double dt;
  uint32_t sequence = 0;
  uint64_t captured_tick = 0;
  std::vector<TrackObs> tracks;

  ScriptedCamera(std::string n, double tick_dt) : name(std::move(n)), dt(tick_dt) {}
  void publish(uint64_t tick, std::vector<TrackObs> t) {
    ++sequence;
    captured_tick = tick;
    tracks = std::move(t);
  }
  [[nodiscard]] TrackSet set(uint64_t tick) const {
    return TrackSet{name, sequence, static_cast<double>(tick - captured_tick) * dt, tracks};
  }
};

inline float dist(Vec2 a, Vec2 b) {
  return length(a - b);
}

inline size_t count_events(const std::vector<PersonEvent>& ev, PersonEvent::Kind k) {
  size_t n = 0;
  for (const PersonEvent& e : ev) n += e.kind == k;
  return n;
}

}  // namespace throng::test
