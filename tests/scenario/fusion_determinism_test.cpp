// Record/replay relies on it: the same scene, seed and track input give the same world, tick
// for tick (World::state_hash), with ghosts walking among a virtual crowd, and for any number
// of simulation threads.

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "unit/fusion_support.hpp"

namespace throng::test {
namespace {

SceneDesc crowd_scene() {
  SceneDesc s = fusion_scene();
  s.goals = {{"w", Area::make_rect({0.5f, 0.5f}, {3, 11.5f}), {}},
             {"e", Area::make_rect({17, 0.5f}, {19.5f, 11.5f}), {}}};
  s.plans = {make_plan("across", {0, 1}, PlanOrder::Random)};
  s.spawners = {make_spawner("all", Area::make_rect({1, 1}, {19, 11}), 60)};
  return s;
}

// The input of tick `tick`: camera a sees people 1-3 until 2 s and again from 3 s (a restart:
// new ids, sequence from 1); camera b sees person 3 and 4 all along, b's set arrives every 5
// ticks and a's every 3. Unsorted track order, as a tracker may send them.
TickTracks input_at(uint64_t tick, double dt) {
  const double t = static_cast<double>(tick) * dt;
  const auto at = [&](int k) {
    const auto tf = static_cast<float>(t);
    return Vec2{3.0f + 0.9f * tf + static_cast<float>(k), 2.0f + 2.0f * static_cast<float>(k)};
  };
  TickTracks in;
  const bool a_up = t < 2.0 || t >= 3.0;
  const uint64_t a_last = tick - tick % 3;
  const uint32_t a_base = t < 2.5 ? 1 : 50;
  const auto a_seq = static_cast<uint32_t>(t < 2.5 ? a_last / 3 + 1 : (a_last - 180) / 3 + 1);
  if (a_up) {
    TrackSet a{"a", a_seq, static_cast<double>(tick - a_last) * dt, {}};
    const double ta = static_cast<double>(a_last) * dt;
    for (int k = 2; k >= 0; --k) {
      const auto dk = static_cast<float>(ta - t);
      a.tracks.push_back(
          track(a_base + static_cast<uint32_t>(k), at(k) + Vec2{0.9f * dk, 0}, {0.9f, 0}));
    }
    in.cameras.push_back(a);
  }
  const uint64_t b_last = tick - tick % 5;
  const double tb = static_cast<double>(b_last) * dt;
  TrackSet b{
      "b", static_cast<uint32_t>(b_last / 5 + 1), static_cast<double>(tick - b_last) * dt, {}};
  for (int k = 2; k <= 3; ++k) {
    const auto dk = static_cast<float>(tb - t);
    b.tracks.push_back(
        track(10 + static_cast<uint32_t>(k), at(k) + Vec2{0.9f * dk, 0.1f}, {0.9f, 0}));
  }
  in.cameras.push_back(b);
  return in;
}

struct Trace {
  std::vector<uint64_t> hashes;
  Fusion::Stats stats{};
  std::vector<uint32_t> ids;
};

Trace run(unsigned threads) {
  const SceneDesc s = crowd_scene();
  World w = make_world(s, threads);
  Fusion f(s.fusion, s);
  Trace tr;
  for (uint64_t tick = 0; tick < 5 * 60; ++tick) {
    f.update(w, input_at(tick, s.sim.dt));
    w.step();
    tr.hashes.push_back(w.state_hash());
  }
  tr.stats = f.stats();
  for (const auto& p : f.people()) tr.ids.push_back(p.id);
  return tr;
}

TEST(FusionDeterminism, SameInputsGiveTheSameWorldEveryTick) {
  const Trace one = run(1);
  const Trace again = run(1);
  const Trace threaded = run(3);
  ASSERT_EQ(one.hashes.size(), again.hashes.size());
  for (size_t i = 0; i < one.hashes.size(); ++i) {
    ASSERT_EQ(one.hashes[i], again.hashes[i]) << "tick " << i;
    ASSERT_EQ(one.hashes[i], threaded.hashes[i]) << "tick " << i << " (3 threads)";
  }
  EXPECT_EQ(one.ids, again.ids);
  EXPECT_EQ(one.stats.ghosted, again.stats.ghosted);
  EXPECT_EQ(one.stats.returned, again.stats.returned);
  // The run exercised what it is meant to: ghosts, returns, a merge.
  EXPECT_GE(one.stats.ghosted, 2u);
  EXPECT_GE(one.stats.returned, 2u);
  EXPECT_GE(one.stats.merged, 1u);
  EXPECT_EQ(one.ids.size(), 4u);
}

// And the input matters: a different track input gives a different world (the hash is not
// blind to fusion).
TEST(FusionDeterminism, DifferentInputsGiveDifferentWorlds) {
  const SceneDesc s = crowd_scene();
  World w1 = make_world(s), w2 = make_world(s);
  Fusion f1(s.fusion, s), f2(s.fusion, s);
  f1.update(w1, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5})}}}});
  f2.update(w2, TickTracks{{TrackSet{"a", 1, 0.0, {track(1, {5, 5.01f})}}}});
  w1.step();
  w2.step();
  EXPECT_NE(w1.state_hash(), w2.state_hash());
}

}  // namespace
}  // namespace throng::test
