// throng-bench-protocol: snapshot codec size, speed and client-visible quality on a walking
// crowd.
//
// The plaza scene (content/scenes/plaza.json) tiled to 10,000 agents walks for 10 s of sim
// time, then a snapshot is taken every 2 ticks (30 snapshots/s at 60 Hz): the world quantized
// as a server would send it (wire id stable per agent, kind from the simulation, heading from
// the velocity, the previous heading when stopped). As a server does, each snapshot is encoded
// against the *decoded* view (EncodedSnapshot::view) of the one `lag` snapshots before it (the
// baseline a client on loopback, lag 1, or a slower one acked); the chain starts with full
// snapshots and is measured from snapshot kFirstMeasured on (the steady state of a client that
// joined 1 s earlier). The recording is quantized from the simulation's own velocities, which
// the quality counters compare against.
//
//   BM_Delta/lag   delta encoding; counters bits_per_moving_agent (coded bits / agents faster
//                  than 0.1 m/s), bits_per_agent, bytes_per_snapshot, parts_per_snapshot, and
//                  what clients see of moving agents: vel_rms_mps / vel_max_mps (derived
//                  velocity vs the simulation's, vector error), heading_rms_deg / heading_max_deg
//                  (decoded heading vs the simulation velocity's direction), heading_rms_deg_fast
//                  (agents faster than 0.5 m/s), heading_explicit_fraction
//   BM_DeltaHeadingTolerance/t   lag 1 with EncodeOptions::heading_tolerance = t steps
//   BM_Full        no baseline; bits_per_agent; quality of the exact velocities for comparison
//   BM_DecodeDelta/lag, BM_DecodeFull   decoding every part and assembling (checked against
//                  EncodedSnapshot::view once per snapshot)
//   lineage_*      (on BM_Delta/1) how soon two clients that joined at different times hold
//                  equal views
// Time per iteration = one snapshot. Target (issue 3): ≤ 4 bits per moving agent per snapshot.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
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
constexpr size_t kSnapshots = 96;
constexpr size_t kFirstMeasured = 30;
constexpr float kMovingSpeed = 0.1f;  // m/s

// The simulation's velocity of one agent of a view (same order as View::agents).
struct Truth {
  float vx = 0, vy = 0;
  float x = 0, y = 0;
  [[nodiscard]] bool moving() const { return std::hypot(vx, vy) > kMovingSpeed; }
};

struct Recording {
  protocol::Quantization q;
  std::vector<View> views;                // the encoder's input targets
  std::vector<std::vector<Truth>> truth;  // per view, per agent
  std::vector<size_t> moving;             // agents faster than kMovingSpeed, per view
};

// Quantizes the world as the server would: wire ids in order of first appearance.
class Recorder {
public:
  explicit Recorder(const protocol::Quantization& q) : q_(q) {}
  void capture(const sim::World& w, Recording& r) {
    View v;
    v.tick = static_cast<uint32_t>(w.tick());
    const auto px = w.pos_x(), py = w.pos_y(), vx = w.vel_x(), vy = w.vel_y();
    const auto kinds = w.kinds();
    std::vector<std::pair<AgentState, Truth>> agents;
    agents.reserve(w.size());
    for (size_t i = 0; i < w.size(); ++i) {
      auto [it, fresh] = ids_.try_emplace(w.id_at(i).packed(), Known{next_id_, 0});
      if (fresh) ++next_id_;
      const AgentState a =
          q_.quantize(it->second.wire, px[i], py[i], vx[i], vy[i], NAN,
                      static_cast<protocol::WireKind>(kinds[i]), 0, 0, it->second.heading);
      it->second.heading = a.heading;
      agents.push_back({a, Truth{vx[i], vy[i], px[i], py[i]}});
    }
    std::sort(agents.begin(), agents.end(),
              [](const auto& a, const auto& b) { return a.first.id < b.first.id; });
    std::vector<Truth> truth;
    size_t moving = 0;
    for (const auto& [a, t] : agents) {
      v.agents.push_back(a);
      truth.push_back(t);
      moving += t.moving() ? 1 : 0;
    }
    r.views.push_back(std::move(v));
    r.truth.push_back(std::move(truth));
    r.moving.push_back(moving);
  }

private:
  struct Known {
    uint32_t wire;
    uint16_t heading;
  };
  protocol::Quantization q_;
  std::unordered_map<uint64_t, Known> ids_;
  uint32_t next_id_ = 1;
};

const Recording& recording() {
  static const Recording rec = [] {
    auto w = sim::World::create(test::tiled_plaza(kAgents), sim::WorldOptions{1});
    if (!w) {
      std::fprintf(stderr, "plaza: %s\n", w.error().message.c_str());
      std::abort();
    }
    const auto& b = w->scene().bounds;
    Recording r;
    r.q = protocol::Quantization{b.min.x, b.min.y, b.max.x, b.max.y, 60};
    Recorder recorder(r.q);
    w->step(kWarmupTicks);
    for (size_t s = 0; s < kSnapshots; ++s) {
      recorder.capture(*w, r);
      w->step(kTicksPerSnapshot);
    }
    return r;
  }();
  return rec;
}

// What a client with `lag` holds: snapshot i decoded, encoded against snapshot i - lag decoded
// (full for the first `lag`). chain[i] is EncodedSnapshot::view, which the tests prove equal to
// the decoded parts.
struct Chain {
  std::vector<protocol::ViewPtr> views;
  std::vector<protocol::EncodedSnapshot> encoded;  // encoded[i]: snapshot i (full for i < lag)
};

const Chain& chain(size_t lag, uint16_t heading_tolerance) {
  static std::map<std::pair<size_t, uint16_t>, Chain> chains;
  auto [it, fresh] = chains.try_emplace({lag, heading_tolerance});
  if (!fresh) return it->second;
  const Recording& r = recording();
  protocol::EncodeOptions o;
  o.heading_tolerance = heading_tolerance;
  Chain& c = it->second;
  for (size_t i = 0; i < r.views.size(); ++i) {
    const View* base = i < lag ? nullptr : c.views[i - lag].get();
    c.encoded.push_back(protocol::encode_snapshot(r.q, base, r.views[i], 0, o));
    c.views.push_back(c.encoded.back().view);
  }
  return c;
}

double angle_deg(double a) {  // into (-180, 180]
  a = std::remainder(a, 2 * std::numbers::pi);
  return std::fabs(a) * 180 / std::numbers::pi;
}

// Errors of what clients see for moving agents, over snapshots kFirstMeasured … end: the
// velocity (vector error, m/s) and the heading (degrees) against the simulation's velocity; the
// heading also for agents faster than kFastSpeed alone (slow agents' directions are mostly
// estimation noise), and the fraction of moving agents whose heading is not their velocity's
// (coded explicitly).
constexpr float kFastSpeed = 0.5f;  // m/s
void report_quality(benchmark::State& state, const std::vector<protocol::ViewPtr>& views) {
  const Recording& r = recording();
  double v2 = 0, vmax = 0, h2 = 0, hmax = 0, h2_fast = 0;
  size_t n = 0, n_fast = 0, explicit_heading = 0;
  for (size_t i = kFirstMeasured; i < views.size(); ++i) {
    const auto& got = views[i]->agents;
    if (got.size() != r.truth[i].size()) {
      state.SkipWithError("decoded view has other agents than the target");
      return;
    }
    for (size_t k = 0; k < got.size(); ++k) {
      const Truth& t = r.truth[i][k];
      if (!t.moving()) continue;
      const AgentState& a = got[k];
      const double ev = std::hypot(protocol::Quantization::vx_of(a) - t.vx,
                                   protocol::Quantization::vy_of(a) - t.vy);
      const double eh =
          angle_deg(protocol::Quantization::heading_rad_of(a) - std::atan2(t.vy, t.vx));
      v2 += ev * ev;
      h2 += eh * eh;
      vmax = std::max(vmax, ev);
      hmax = std::max(hmax, eh);
      ++n;
      if (std::hypot(t.vx, t.vy) > kFastSpeed) {
        h2_fast += eh * eh;
        ++n_fast;
      }
      if ((a.vx == 0 && a.vy == 0) || a.heading != protocol::heading_of(a.vx, a.vy)) {
        ++explicit_heading;
      }
    }
  }
  const double dn = std::max<double>(1, static_cast<double>(n));
  state.counters["vel_rms_mps"] = std::sqrt(v2 / dn);
  state.counters["vel_max_mps"] = vmax;
  state.counters["heading_rms_deg"] = std::sqrt(h2 / dn);
  state.counters["heading_max_deg"] = hmax;
  state.counters["heading_rms_deg_fast"] =
      std::sqrt(h2_fast / std::max<double>(1, static_cast<double>(n_fast)));
  state.counters["heading_explicit_fraction"] = static_cast<double>(explicit_heading) / dn;
}

void report_size(benchmark::State& state, size_t snapshots, size_t bits, size_t bytes, size_t parts,
                 size_t agents, size_t moving) {
  const auto n = static_cast<double>(snapshots);
  state.counters["bits_per_moving_agent"] = static_cast<double>(bits) / static_cast<double>(moving);
  state.counters["bits_per_agent"] = static_cast<double>(bits) / static_cast<double>(agents);
  state.counters["bytes_per_snapshot"] = static_cast<double>(bytes) / n;
  state.counters["parts_per_snapshot"] = static_cast<double>(parts) / n;
  state.counters["agents"] = static_cast<double>(agents) / n;
  state.counters["moving_fraction"] = static_cast<double>(moving) / static_cast<double>(agents);
}

// Encodes snapshot i against the decoded snapshot i - lag (lag 0: full) for i = kFirstMeasured
// … end, round and round; the sizes are those of the chain (the same bytes: encoding is pure).
void encode_bench(benchmark::State& state, size_t lag, uint16_t heading_tolerance) {
  const Recording& r = recording();
  const Chain& c = chain(std::max<size_t>(lag, 1), heading_tolerance);
  protocol::EncodeOptions o;
  o.heading_tolerance = heading_tolerance;
  size_t i = kFirstMeasured, snapshots = 0, bits = 0, bytes = 0, parts = 0, agents = 0;
  size_t moving = 0;
  // One untimed round first: the allocator's and caches' warm-up is not the codec's cost.
  for (size_t w = kFirstMeasured; w < r.views.size(); ++w) {
    benchmark::DoNotOptimize(protocol::encode_snapshot(
        r.q, lag == 0 ? nullptr : c.views[w - lag].get(), r.views[w], 0, o));
  }
  for (auto _ : state) {
    const View* base = lag == 0 ? nullptr : c.views[i - lag].get();
    auto enc = protocol::encode_snapshot(r.q, base, r.views[i], 0, o);
    bits += enc.payload_bits;
    bytes += enc.bytes();
    parts += enc.parts.size();
    agents += enc.agents;
    moving += r.moving[i];
    ++snapshots;
    benchmark::DoNotOptimize(enc);
    if (++i == r.views.size()) i = kFirstMeasured;
  }
  report_size(state, snapshots, bits, bytes, parts, agents, moving);
  if (lag == 0) {
    std::vector<protocol::ViewPtr> full;
    for (const View& v : r.views) full.push_back(std::make_shared<const View>(v));
    report_quality(state, full);
  } else {
    report_quality(state, c.views);
  }
}

// Two clients that joined kJoinGap snapshots apart (each starting from a full snapshot, then
// deltas one snapshot back): their decoded views at the same tick differ only in the derived
// velocities and headings, and only until the filter has forgotten the start. A server can
// share one encoding between them (same baseline, same bytes) only once their views are equal.
// Counters (on BM_Delta/1: the CSV reporter wants every counter in its first run):
// lineage_snapshots_until_equal after the second joined (0: not within the recording),
// lineage_differing_agents_first (at the second's first delta).
constexpr size_t kJoinGap = 5;
void report_lineages(benchmark::State& state) {
  const Recording& r = recording();
  const Chain& a = chain(1, protocol::EncodeOptions{}.heading_tolerance);
  protocol::ViewPtr b = protocol::encode_snapshot(r.q, nullptr, r.views[kJoinGap], 0).view;
  size_t until = 0, first = 0;
  for (size_t i = kJoinGap + 1; i < r.views.size() && until == 0; ++i) {
    b = protocol::encode_snapshot(r.q, b.get(), r.views[i], 0).view;
    size_t differ = 0;
    for (size_t k = 0; k < b->agents.size(); ++k) {
      differ += b->agents[k] == a.views[i]->agents[k] ? 0 : 1;
    }
    if (i == kJoinGap + 1) first = differ;
    if (differ == 0) until = i - kJoinGap;
  }
  state.counters["lineage_snapshots_until_equal"] = static_cast<double>(until);
  state.counters["lineage_differing_agents_first"] = static_cast<double>(first);
}

void BM_Delta(benchmark::State& state) {
  encode_bench(state, static_cast<size_t>(state.range(0)),
               protocol::EncodeOptions{}.heading_tolerance);
  if (state.range(0) == 1) report_lineages(state);
}
void BM_DeltaHeadingTolerance(benchmark::State& state) {
  encode_bench(state, 1, static_cast<uint16_t>(state.range(0)));
}
void BM_Full(benchmark::State& state) {
  encode_bench(state, 0, protocol::EncodeOptions{}.heading_tolerance);
}

// Decodes snapshot i against the decoded snapshot i - lag (0: full), checking the result.
void decode_bench(benchmark::State& state, size_t lag) {
  const Recording& r = recording();
  const Chain& c = chain(std::max<size_t>(lag, 1), protocol::EncodeOptions{}.heading_tolerance);
  std::vector<protocol::EncodedSnapshot> full;
  if (lag == 0) {
    for (const View& v : r.views) full.push_back(protocol::encode_snapshot(r.q, nullptr, v, 0));
  }
  size_t i = kFirstMeasured;
  for (auto _ : state) {
    const View* base = lag == 0 ? nullptr : c.views[i - lag].get();
    const auto& enc = lag == 0 ? full[i] : c.encoded[i];
    std::vector<protocol::DecodedPart> parts;
    parts.reserve(enc.parts.size());
    for (const auto& p : enc.parts) {
      auto d = protocol::decode_part(r.q, base, p);
      if (!d) {
        state.SkipWithError("decode failed");
        return;
      }
      parts.push_back(std::move(*d));
    }
    auto v = protocol::assemble(std::move(parts));
    if (!v || v->agents != enc.view->agents) {
      state.SkipWithError("decoded view differs from EncodedSnapshot::view");
      return;
    }
    if (++i == r.views.size()) i = kFirstMeasured;
  }
}

void BM_DecodeDelta(benchmark::State& state) {
  decode_bench(state, static_cast<size_t>(state.range(0)));
}
void BM_DecodeFull(benchmark::State& state) {
  decode_bench(state, 0);
}

// Iterations are multiples of the measured snapshots, so every snapshot counts the same.
constexpr int64_t kCycle = static_cast<int64_t>(kSnapshots - kFirstMeasured);
BENCHMARK(BM_Delta)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond)->Iterations(10 * kCycle);
BENCHMARK(BM_Full)->Unit(benchmark::kMicrosecond)->Iterations(4 * kCycle);
BENCHMARK(BM_DeltaHeadingTolerance)
    ->Arg(0)
    ->Arg(32)
    ->Arg(64)
    ->Arg(128)
    ->Arg(256)
    ->Arg(1024)
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(kCycle);
BENCHMARK(BM_DecodeDelta)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(10 * kCycle);
BENCHMARK(BM_DecodeFull)->Unit(benchmark::kMicrosecond)->Iterations(4 * kCycle);

}  // namespace

BENCHMARK_MAIN();
