// The show's cost per tick: Director::tick (players, fusion, teams, the mode's rules and the
// world's step) on the default plaza (2,000 agents) with P tracked people walking under one
// scripted camera and four players, against the world's step alone. Counters: ms_tick (the
// whole tick), ms_world (World::step inside it), ms_show (the rest: what issue 6 added).
//
//   throng-bench-show --benchmark_filter='BM_Show/12/.*'

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>

#include "throng/game/director.hpp"
#include "throng/scene/scene_loader.hpp"

namespace {

using throng::fusion::TickTracks;
using throng::fusion::TrackObs;
using throng::fusion::TrackSet;

throng::sim::SceneDesc plaza(throng::sim::GameMode mode) {
  auto s =
      throng::scene::load_scene_file(std::string(THRONG_SOURCE_DIR) + "/content/scenes/plaza.json");
  if (!s) std::abort();
  s->game.mode = mode;
  return std::move(*s);
}

// P people walking back and forth along rows of the plaza's south half, seen by one camera.
TickTracks camera(int people, uint64_t tick, double dt) {
  TickTracks out;
  TrackSet set;
  set.camera = "bench";
  set.sequence = static_cast<uint32_t>(tick / 2);  // a 30 fps camera under a 60 Hz world
  set.age_s = 0.02;
  const double t = static_cast<double>(tick) * dt;
  for (int k = 0; k < people; ++k) {
    const double phase = t * 0.05 + 0.37 * k;
    const double u = phase - std::floor(phase);
    const double x = 3.0 + 34.0 * (u < 0.5 ? 2 * u : 2 - 2 * u);
    const double vx = (u < 0.5 ? 1.0 : -1.0) * 34.0 * 2 * 0.05;
    TrackObs o;
    o.id = static_cast<uint32_t>(k + 1);
    o.x = static_cast<float>(x);
    o.y = static_cast<float>(1.5 + 0.8 * (k % 12));
    o.vx = static_cast<float>(vx);
    set.tracks.push_back(o);
  }
  out.cameras.push_back(std::move(set));
  return out;
}

void BM_Show(benchmark::State& state) {
  const int people = static_cast<int>(state.range(0));
  const auto mode = static_cast<throng::sim::GameMode>(state.range(1));
  auto director = throng::game::Director::create(plaza(mode), {1});
  if (!director) {
    state.SkipWithError(director.error().message.c_str());
    return;
  }
  auto& d = **director;
  const double dt = d.world().scene().sim.dt;
  const std::vector<throng::net::Command> join{
      throng::net::PlayerJoined{1, "a"}, throng::net::PlayerJoined{2, "b"},
      throng::net::PlayerJoined{3, "c"}, throng::net::PlayerJoined{4, "d"}};
  uint64_t tick = 0;
  d.tick(join, camera(people, tick++, dt));
  for (; tick < 300; ++tick) d.tick({}, camera(people, tick, dt));  // teams formed, warm
  double world_ms = 0, tick_ms = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<throng::net::Command> input;
    const auto a = static_cast<int16_t>(30000 * std::cos(0.01 * static_cast<double>(tick)));
    input.push_back(throng::net::PlayerInput{1, {a, 0, 0}});
    d.tick(input, camera(people, tick++, dt));
    tick_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    world_ms += d.world().profile().total;
  }
  const auto iters = static_cast<double>(state.iterations());
  state.counters["agents"] = static_cast<double>(d.world().size());
  state.counters["people"] = static_cast<double>(d.fusion().people().size());
  state.counters["teams"] = static_cast<double>(d.teams().teams().size());
  state.counters["ms_tick"] = tick_ms / iters;
  state.counters["ms_world"] = world_ms / iters;
  state.counters["ms_show"] = (tick_ms - world_ms) / iters;
}

BENCHMARK(BM_Show)
    ->ArgsProduct({{0, 12, 48}, {0, 1}})  // people; mode 0 installation, 1 herding
    ->Iterations(1200)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
