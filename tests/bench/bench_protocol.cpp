// throng-bench-protocol: snapshot codec size and speed on a walking crowd.
//
// The plaza scene (content/scenes/plaza.json) tiled to 10,000 agents walks for 10 s of sim
// time, then a snapshot is taken every 2 ticks (30 snapshots/s at 60 Hz): the world quantized
// as a server would send it (wire id stable per agent, kind from the simulation, heading from
// the velocity, the previous heading when stopped). Each snapshot is encoded against the one
// `lag` snapshots before it, the baseline a client on loopback (lag 1) or a slower one acked.
//
//   BM_Delta/lag   delta encoding; counters bits_per_moving_agent (coded bits / agents faster
//                  than 0.1 m/s), bits_per_agent, bytes_per_snapshot, parts_per_snapshot
//   BM_Full        no baseline; bits_per_agent
//   BM_DecodeDelta/lag, BM_DecodeFull   decoding every part and assembling
//   BM_DeltaVelocityStep/k   lag 1 with velocities rounded to multiples of k wire steps (k × 2
//                  cm/s): what a coarser velocity quantum would cost, without changing the wire
// Time per iteration = one snapshot. Target (issue 3): ≤ 4 bits per moving agent per snapshot.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>
#include <vector>

#include "../support/bench_scenes.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/sim/world.hpp"

using namespace throng;
using protocol::AgentState;
using protocol::View;

namespace {

constexpr int64_t kAgents = 10000;
constexpr int kWarmupTicks = 600;  // 10 s at 60 Hz
constexpr int kTicksPerSnapshot = 2;
constexpr int kSnapshots = 64;
constexpr float kMovingSpeed = 0.1f;  // m/s

struct Recording {
  protocol::Quantization q;
  std::vector<View> views;
  std::vector<size_t> moving;  // agents faster than kMovingSpeed, per view
};

// Quantizes the world as the server would: wire ids in order of first appearance.
class Recorder {
public:
  Recorder(const protocol::Quantization& q, int velocity_step) : q_(q), step_(velocity_step) {}
  View capture(const sim::World& w, size_t& moving) {
    View v;
    v.tick = static_cast<uint32_t>(w.tick());
    const auto px = w.pos_x(), py = w.pos_y(), vx = w.vel_x(), vy = w.vel_y();
    const auto kinds = w.kinds();
    moving = 0;
    v.agents.reserve(w.size());
    for (size_t i = 0; i < w.size(); ++i) {
      auto [it, fresh] = ids_.try_emplace(w.id_at(i).packed(), Known{next_id_, 0});
      if (fresh) ++next_id_;
      const float s = static_cast<float>(step_) / protocol::kVelocityStepsPerMps;
      const float qvx = std::round(vx[i] / s) * s, qvy = std::round(vy[i] / s) * s;
      const AgentState a =
          q_.quantize(it->second.wire, px[i], py[i], qvx, qvy, NAN,
                      static_cast<protocol::WireKind>(kinds[i]), 0, 0, it->second.heading);
      it->second.heading = a.heading;
      if (std::hypot(vx[i], vy[i]) > kMovingSpeed) ++moving;
      v.agents.push_back(a);
    }
    std::sort(v.agents.begin(), v.agents.end(),
              [](const AgentState& a, const AgentState& b) { return a.id < b.id; });
    return v;
  }

private:
  struct Known {
    uint32_t wire;
    uint16_t heading;
  };
  protocol::Quantization q_;
  int step_;
  std::unordered_map<uint64_t, Known> ids_;
  uint32_t next_id_ = 1;
};

Recording record(int velocity_step) {
  auto w = sim::World::create(test::tiled_plaza(kAgents), sim::WorldOptions{1});
  if (!w) {
    std::fprintf(stderr, "plaza: %s\n", w.error().message.c_str());
    std::abort();
  }
  const auto& b = w->scene().bounds;
  Recording r;
  r.q = protocol::Quantization{b.min.x, b.min.y, b.max.x, b.max.y, 60};
  Recorder rec_(r.q, velocity_step);
  w->step(kWarmupTicks);
  for (int s = 0; s < kSnapshots; ++s) {
    size_t moving = 0;
    r.views.push_back(rec_.capture(*w, moving));
    r.moving.push_back(moving);
    w->step(kTicksPerSnapshot);
  }
  return r;
}

const Recording& recording() {
  static const Recording rec = record(1);
  return rec;
}

void report(benchmark::State& state, size_t snapshots, size_t bits, size_t bytes, size_t parts,
            size_t agents, size_t moving) {
  const auto n = static_cast<double>(snapshots);
  state.counters["bits_per_moving_agent"] = static_cast<double>(bits) / static_cast<double>(moving);
  state.counters["bits_per_agent"] = static_cast<double>(bits) / static_cast<double>(agents);
  state.counters["bytes_per_snapshot"] = static_cast<double>(bytes) / n;
  state.counters["parts_per_snapshot"] = static_cast<double>(parts) / n;
  state.counters["agents"] = static_cast<double>(agents) / n;
  state.counters["moving_fraction"] = static_cast<double>(moving) / static_cast<double>(agents);
}

void BM_Delta(benchmark::State& state) {
  const Recording& r = recording();
  const auto lag = static_cast<size_t>(state.range(0));
  size_t i = lag, snapshots = 0, bits = 0, bytes = 0, parts = 0, agents = 0, moving = 0;
  for (auto _ : state) {
    auto enc = protocol::encode_snapshot(r.q, &r.views[i - lag], r.views[i], 0);
    bits += enc.payload_bits;
    bytes += enc.bytes();
    parts += enc.parts.size();
    agents += enc.agents;
    moving += r.moving[i];
    ++snapshots;
    benchmark::DoNotOptimize(enc);
    if (++i == r.views.size()) i = lag;
  }
  report(state, snapshots, bits, bytes, parts, agents, moving);
}

void BM_DeltaVelocityStep(benchmark::State& state) {
  const Recording r = record(static_cast<int>(state.range(0)));
  size_t i = 1, snapshots = 0, bits = 0, bytes = 0, parts = 0, agents = 0, moving = 0;
  for (auto _ : state) {
    auto enc = protocol::encode_snapshot(r.q, &r.views[i - 1], r.views[i], 0);
    bits += enc.payload_bits;
    bytes += enc.bytes();
    parts += enc.parts.size();
    agents += enc.agents;
    moving += r.moving[i];
    ++snapshots;
    benchmark::DoNotOptimize(enc);
    if (++i == r.views.size()) i = 1;
  }
  report(state, snapshots, bits, bytes, parts, agents, moving);
}

void BM_Full(benchmark::State& state) {
  const Recording& r = recording();
  size_t i = 0, snapshots = 0, bits = 0, bytes = 0, parts = 0, agents = 0, moving = 0;
  for (auto _ : state) {
    auto enc = protocol::encode_snapshot(r.q, nullptr, r.views[i], 0);
    bits += enc.payload_bits;
    bytes += enc.bytes();
    parts += enc.parts.size();
    agents += enc.agents;
    moving += r.moving[i];
    ++snapshots;
    benchmark::DoNotOptimize(enc);
    if (++i == r.views.size()) i = 0;
  }
  report(state, snapshots, bits, bytes, parts, agents, moving);
}

// Decodes snapshot i against `lag` back (0: full), checking the result once per snapshot.
void decode_bench(benchmark::State& state, size_t lag) {
  const Recording& r = recording();
  std::vector<protocol::EncodedSnapshot> encoded;
  for (size_t i = lag == 0 ? 0 : lag; i < r.views.size(); ++i) {
    encoded.push_back(
        protocol::encode_snapshot(r.q, lag ? &r.views[i - lag] : nullptr, r.views[i], 0));
  }
  size_t k = 0;
  for (auto _ : state) {
    const size_t i = k + lag;
    std::vector<protocol::DecodedPart> parts;
    for (const auto& p : encoded[k].parts) {
      auto d = protocol::decode_part(r.q, lag ? &r.views[i - lag] : nullptr, p);
      if (!d) {
        state.SkipWithError("decode failed");
        return;
      }
      parts.push_back(std::move(*d));
    }
    auto v = protocol::assemble(std::move(parts));
    if (!v || v->agents != r.views[i].agents) {
      state.SkipWithError("decoded view differs from the target");
      return;
    }
    if (++k == encoded.size()) k = 0;
  }
}

void BM_DecodeDelta(benchmark::State& state) {
  decode_bench(state, static_cast<size_t>(state.range(0)));
}
void BM_DecodeFull(benchmark::State& state) {
  decode_bench(state, 0);
}

BENCHMARK(BM_Delta)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Full)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DeltaVelocityStep)->Arg(5)->Unit(benchmark::kMicrosecond)->Iterations(200);
BENCHMARK(BM_DecodeDelta)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DecodeFull)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
