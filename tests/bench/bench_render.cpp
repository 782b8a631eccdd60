// Frames per second of the renderer headless (EGL surfaceless; llvmpipe without a GPU) at
// 1280x720: 1k / 10k / 100k agents spread over a plaza-sized floor (40 m x 30 m, the default
// scene; and the 120 m x 90 m tiled plaza of plaza_10k.json), a mix of kinds as in a show
// (mostly virtual, some tracked people and ghosts, a few players, teams), HUD on.
//
//   BM_Draw      one iteration = draw + glFinish (what a window pays before swapping)
//   BM_Readback  draw + the RGB readback (what a headless recording pays per frame)
//
// Arguments: agents, floor (0: plaza 40x30, 1: tiled 120x90), MSAA samples. Real time: the
// work is on llvmpipe's threads, not this one. Counters: fps (frames per wall second);
// cpu_ms (the whole process's CPU time per frame, llvmpipe's threads included: what a frame
// costs whatever else the machine runs; with both cores free the wall time is about half);
// load (the 1-minute load average at the end: other work on the machine slows the wall time).

#include <benchmark/benchmark.h>

#include <time.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include "throng/render/camera.hpp"
#include "throng/render/headless.hpp"
#include "throng/render/renderer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

namespace {

using namespace throng::render;

constexpr int kWidth = 1280, kHeight = 720;

FloorPlan floor_plan(int tiled) {
  FloorPlan plan;
  plan.name = tiled ? "plaza 3x3" : "plaza";
  const int n = tiled ? 3 : 1;
  plan.max_x = 40.0f * static_cast<float>(n);
  plan.max_y = 30.0f * static_cast<float>(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const float ox = 40.0f * static_cast<float>(i), oy = 30.0f * static_cast<float>(j);
      // The fountain's square and two benches, as in content/scenes/plaza.json.
      plan.walls.push_back({ox + 18, oy + 13, ox + 22, oy + 13});
      plan.walls.push_back({ox + 22, oy + 13, ox + 22, oy + 17});
      plan.walls.push_back({ox + 22, oy + 17, ox + 18, oy + 17});
      plan.walls.push_back({ox + 18, oy + 17, ox + 18, oy + 13});
      plan.walls.push_back({ox + 8, oy + 15, ox + 11, oy + 15});
      plan.walls.push_back({ox + 29, oy + 15, ox + 32, oy + 15});
    }
  plan.zones = {{"capture: west pen", 1, 20, 6, 27}, {"capture: east pen", 34, 20, 39, 27}};
  for (uint8_t t = 1; t <= 8; ++t) plan.teams.push_back({t, "team", 0x56B4E9u * t});
  return plan;
}

std::vector<AgentInstance> crowd(std::size_t n, const FloorPlan& plan) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> ux(plan.min_x, plan.max_x), uy(plan.min_y, plan.max_y);
  std::uniform_real_distribution<float> uh(0, 6.2831853f);
  std::vector<AgentInstance> agents(n);
  for (std::size_t i = 0; i < n; ++i) {
    AgentInstance& a = agents[i];
    a.id = static_cast<uint32_t>(i + 1);
    a.x = ux(rng);
    a.y = uy(rng);
    a.heading = uh(rng);
    const std::size_t k = i % 200;  // 1% tracked, 0.5% ghosts, 0.5% players, 10% in teams
    if (k < 2) {
      a.kind = static_cast<uint8_t>(AgentKind::Tracked);
      a.flags = kAgentLeader;
    } else if (k < 3) {
      a.kind = static_cast<uint8_t>(AgentKind::Tracked);
      a.flags = kAgentGhost;
    } else if (k < 4) {
      a.kind = static_cast<uint8_t>(AgentKind::Remote);
      a.flags = kAgentPlayer | kAgentLeader;
    }
    if (k < 20) a.team = static_cast<uint8_t>(1 + i % 8);
  }
  agents[3].mark = kMarkOwnLeader;
  return agents;
}

struct Scene {
  Scene(int count, int tiled, int samples)
      : ctx(kWidth, kHeight, samples),
        plan(floor_plan(tiled)),
        agents(crowd(static_cast<std::size_t>(count), plan)) {
    frame.plan = &plan;
    frame.agents = agents;
    frame.view = fit_view(plan, kWidth, kHeight);
    frame.hud.fps = 60;
    frame.hud.virtual_agents = static_cast<uint32_t>(count);
    frame.hud.mode = "installation";
    frame.hud.status = "benchmark";
    frame.trails = true;
    ctx.bind();
  }
  HeadlessContext ctx;
  Renderer renderer;
  FloorPlan plan;
  std::vector<AgentInstance> agents;
  Frame frame;
};

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void run(benchmark::State& state, bool readback) {
  Scene scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
              static_cast<int>(state.range(2)));
  std::vector<uint8_t> rgb;
  double t = 0;
  // One frame first: llvmpipe compiles the shaders' variants on their first use.
  scene.renderer.draw(scene.frame);
  glFinish();
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    // The crowd moves a little each frame (a fresh upload, as from the network).
    for (std::size_t i = 0; i < scene.agents.size(); i += 97) scene.agents[i].x += 0.01f;
    scene.frame.time_s = t += 1.0 / 60;
    scene.renderer.draw(scene.frame);
    if (readback)
      scene.ctx.read_rgb(rgb);
    else
      glFinish();
  }
  const double frames = static_cast<double>(state.iterations());
  state.counters["fps"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = 1e3 * (process_cpu_s() - cpu0) / std::max(frames, 1.0);
  double load[1] = {0};
  if (getloadavg(load, 1) == 1) state.counters["load"] = load[0];
  state.SetLabel(scene.ctx.gl_renderer());
}

void BM_Draw(benchmark::State& state) {
  run(state, false);
}
void BM_Readback(benchmark::State& state) {
  run(state, true);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"agents", "tiled", "msaa"});
  for (const int samples : {0, 4})
    for (const int n : {1000, 10000, 100000}) {
      b->Args({n, 0, samples});
      if (n >= 10000) b->Args({n, 1, samples});
    }
  b->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
}

BENCHMARK(BM_Draw)->Apply(sizes);
BENCHMARK(BM_Readback)->Apply(sizes);

}  // namespace

BENCHMARK_MAIN();
