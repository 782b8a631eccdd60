// Snapshot codec properties: for random worlds, baselines, adds, removes, held agents, ticks
// across the wrap, agents on the bounds and extreme velocities, every part decodes on its own
// to exactly the encoder's reconstruction (EncodedSnapshot::view) in its range, the parts
// assemble to it, and it is what SPEC.md says a client gets (recomputed here independently:
// positions and attributes as given, velocities of kept agents derived, adds as given).
// Chains of deltas, each against the previous decoded view, stay exact. Damaged parts are
// refused with a reason, never a crash.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <ostream>
#include <random>

#include "throng/protocol/snapshot.hpp"

namespace throng::protocol {

// Readable failures (gtest would print the bytes, padding included).
void PrintTo(const AgentState& a, std::ostream* os) {
  *os << "{id " << a.id << " x " << a.x << " y " << a.y << " v " << a.vx << "," << a.vy << " h "
      << a.heading << " k" << int{a.kind} << " t" << int{a.team} << " f" << int{a.flags} << "}";
}

namespace {

const Quantization kQ{-20.0f, -10.0f, 60.0f, 50.0f, 60};  // 80 m × 60 m

struct Rng {
  std::mt19937_64 g;
  explicit Rng(uint64_t seed) : g(seed) {}
  int64_t uniform(int64_t lo, int64_t hi) {
    return std::uniform_int_distribution<int64_t>(lo, hi)(g);
  }
  bool chance(double p) { return std::bernoulli_distribution(p)(g); }
};

AgentState random_agent(Rng& r, uint32_t id, const Quantization& q) {
  AgentState a;
  a.id = id;
  const auto mx = static_cast<int64_t>(std::lround((q.max_x - q.min_x) * 100));
  const auto my = static_cast<int64_t>(std::lround((q.max_y - q.min_y) * 100));
  a.x = static_cast<uint16_t>(r.chance(0.05) ? (r.chance(0.5) ? 0 : mx) : r.uniform(0, mx));
  a.y = static_cast<uint16_t>(r.chance(0.05) ? (r.chance(0.5) ? 0 : my) : r.uniform(0, my));
  const int64_t vmax = r.chance(0.05) ? 32767 : 100;
  a.vx = static_cast<int16_t>(r.chance(0.1) ? 0 : r.uniform(-vmax, vmax));
  a.vy = static_cast<int16_t>(r.chance(0.1) ? 0 : r.uniform(-vmax, vmax));
  a.kind = static_cast<uint8_t>(r.uniform(0, 2));
  a.team = static_cast<uint8_t>(r.chance(0.5) ? 0 : r.uniform(1, 255));
  a.flags = static_cast<uint8_t>(r.uniform(0, 15));  // every flag, ghost included
  if ((a.flags & kFlagHeadingFree) == 0 && (a.vx != 0 || a.vy != 0) && r.chance(0.9)) {
    a.heading = heading_of(a.vx, a.vy);
  } else {
    a.heading = static_cast<uint16_t>(r.uniform(0, kHeadingSteps - 1));
  }
  return a;
}

View random_view(Rng& r, uint32_t tick, size_t n, uint32_t id_base, uint32_t id_spread) {
  View v;
  v.tick = tick;
  uint32_t id = id_base;
  for (size_t i = 0; i < n; ++i) {
    id += 1 + static_cast<uint32_t>(r.uniform(0, id_spread));
    v.agents.push_back(random_agent(r, id, kQ));
  }
  return v;
}

// The next world: most agents move as their velocity says (with a little noise and
// acceleration), some are held, some leave, some arrive.
View evolve(Rng& r, const View& base, uint32_t dticks, const Quantization& q) {
  View v;
  v.tick = base.tick + dticks;
  const auto mx = static_cast<int32_t>(std::lround((q.max_x - q.min_x) * 100));
  const auto my = static_cast<int32_t>(std::lround((q.max_y - q.min_y) * 100));
  uint32_t next_new = base.agents.empty() ? 1 : base.agents.back().id + 1;
  for (const AgentState& b : base.agents) {
    if (r.chance(0.03)) continue;                                            // removed
    if (r.chance(0.02)) v.agents.push_back(random_agent(r, next_new++, q));  // new ids go last
    AgentState a = b;
    if (!r.chance(0.1)) {  // not held
      a.x = static_cast<uint16_t>(std::clamp<int32_t>(
          predict_position(b.x, b.vx, dticks, q.tick_rate) + static_cast<int32_t>(r.uniform(-1, 1)),
          0, mx));
      a.y = static_cast<uint16_t>(std::clamp<int32_t>(
          predict_position(b.y, b.vy, dticks, q.tick_rate) + static_cast<int32_t>(r.uniform(-2, 2)),
          0, my));
      a.vx = static_cast<int16_t>(
          std::clamp<int32_t>(b.vx + static_cast<int32_t>(r.uniform(-3, 3)), -32768, 32767));
      a.vy = static_cast<int16_t>(
          std::clamp<int32_t>(b.vy + static_cast<int32_t>(r.uniform(-3, 3)), -32768, 32767));
      if (r.chance(0.01)) a.team = static_cast<uint8_t>(r.uniform(0, 255));
      if (r.chance(0.01)) a.flags ^= kFlagHeadingFree;
      if ((a.flags & kFlagHeadingFree) == 0 && (a.vx != 0 || a.vy != 0)) {
        a.heading = heading_of(a.vx, a.vy);
      } else {
        a.heading = static_cast<uint16_t>((a.heading + r.uniform(-20, 20)) & (kHeadingSteps - 1));
      }
    }
    v.agents.push_back(a);
  }
  std::sort(v.agents.begin(), v.agents.end(),
            [](const AgentState& a, const AgentState& b) { return a.id < b.id; });
  // Adds in the middle of the id space too (ids the baseline skipped).
  for (int i = 0; i < 5 && !base.agents.empty(); ++i) {
    const uint32_t id = static_cast<uint32_t>(r.uniform(0, base.agents.back().id));
    auto it = std::lower_bound(v.agents.begin(), v.agents.end(), id,
                               [](const AgentState& a, uint32_t k) { return a.id < k; });
    const bool in_base =
        std::binary_search(base.agents.begin(), base.agents.end(), AgentState{id},
                           [](const AgentState& a, const AgentState& b) { return a.id < b.id; });
    if ((it == v.agents.end() || it->id != id) && !in_base)
      v.agents.insert(it, random_agent(r, id, q));
  }
  return v;
}

std::vector<AgentState> in_range(const View& v, uint32_t lo, uint32_t hi) {
  std::vector<AgentState> out;
  for (const auto& a : v.agents) {
    if (a.id >= lo && a.id <= hi) out.push_back(a);
  }
  return out;
}

// Decodes every part alone, checks it against the encoder's reconstruction (EncodedSnapshot::
// view) in its range, assembles, and checks the whole against the view too.
View decode_all(const Quantization& q, const View* baseline, const EncodedSnapshot& enc,
                size_t max_part_bytes) {
  EXPECT_NE(enc.view, nullptr);
  if (!enc.view) return {};
  EXPECT_EQ(enc.view->tick, enc.tick);
  std::vector<DecodedPart> parts;
  for (const auto& bytes : enc.parts) {
    EXPECT_LE(bytes.size(), max_part_bytes);
    auto p = decode_part(q, baseline, bytes);
    EXPECT_TRUE(p.has_value()) << drop_name(p.error());
    if (!p) return {};
    EXPECT_EQ(p->agents, in_range(*enc.view, p->header.id_lo, p->header.id_hi));
    EXPECT_EQ(p->header.tick, enc.tick);
    parts.push_back(std::move(*p));
  }
  std::shuffle(parts.begin(), parts.end(), std::mt19937(1));
  auto v = assemble(std::move(parts));
  EXPECT_TRUE(v.has_value());
  if (!v) return {};
  EXPECT_EQ(v->tick, enc.view->tick);
  EXPECT_EQ(v->agents, enc.view->agents);
  return *v;
}

// The agent as the wire can carry it (SPEC.md §5.8: out-of-range values are brought in range).
AgentState legal_ref(AgentState a, const Quantization& q) {
  const auto mx = static_cast<uint16_t>(std::lround((q.max_x - q.min_x) * 100));
  const auto my = static_cast<uint16_t>(std::lround((q.max_y - q.min_y) * 100));
  a.x = std::min(a.x, mx);
  a.y = std::min(a.y, my);
  a.heading &= kHeadingSteps - 1;
  if (a.kind > 2) a.kind = 0;
  a.flags &= kFlagLeader | kFlagPlayer | kFlagHeadingFree | kFlagGhost;
  a.reserved = 0;
  return a;
}

// SPEC.md §5.4's derived velocity, recomputed here from its definition with its own rounding
// (quotient and remainder rather than the codec's ⌊(2|a| + b) / 2b⌋): the measured velocity
// m = round(d · rate / (2 · ticks)) steps, then v = v_b + round((m − v_b) · a) with the gain
// a = A / (A + R), A = (min(ticks, 1024) · 30)², R = rate².
int64_t round_ref(int64_t n, int64_t den) {
  int64_t q = n / den;
  const int64_t r = n % den;
  if (2 * std::abs(r) >= den) q += n < 0 ? -1 : 1;
  return q;
}
int16_t derived_ref(int16_t v_b, int64_t d, uint32_t ticks, uint16_t rate) {
  if (ticks == 0) return v_b;
  const int64_t m = round_ref(d * rate, 2 * int64_t{ticks});
  const int64_t k = int64_t{std::min<uint32_t>(ticks, 1024)} * 30;
  const int64_t a = k * k, r = int64_t{rate} * rate;
  return static_cast<int16_t>(
      std::clamp<int64_t>(v_b + round_ref((m - v_b) * a, a + r), -32768, 32767));
}

// What a client must end up with for `target` encoded against `base` (both legal here), from
// SPEC.md §5.8 and EncodeOptions' heading rule: held agents (given exactly the baseline's
// state, or whose coding would change nothing) are the baseline's; other kept agents have the
// target's position and attributes, derived velocities, and the derived velocity's heading
// unless the rule keeps the given one; adds are the target's as given.
View expected_view(const Quantization& q, const View* base, const View& target,
                   uint16_t tolerance) {
  if (base != nullptr && base->tick == kNoTick) base = nullptr;  // not nameable: sent full
  View out;
  out.tick = target.tick;
  const uint32_t ticks = base ? target.tick - base->tick : 0;
  for (const AgentState& given : target.agents) {
    const AgentState g = legal_ref(given, q);
    const AgentState* b0 = nullptr;
    if (base != nullptr) {
      auto it = std::lower_bound(base->agents.begin(), base->agents.end(), g.id,
                                 [](const AgentState& a, uint32_t id) { return a.id < id; });
      if (it != base->agents.end() && it->id == g.id) b0 = &*it;
    }
    if (b0 == nullptr) {
      out.agents.push_back(g);
      continue;
    }
    const AgentState b = legal_ref(*b0, q);
    if (g == b) {
      out.agents.push_back(b);
      continue;
    }
    AgentState k = g;
    k.vx = derived_ref(b.vx, int64_t{g.x} - b.x, ticks, q.tick_rate);
    k.vy = derived_ref(b.vy, int64_t{g.y} - b.y, ticks, q.tick_rate);
    if ((k.flags & kFlagHeadingFree) == 0 && (k.vx != 0 || k.vy != 0)) {
      const uint16_t h = heading_of(k.vx, k.vy);
      const double given_speed =
          std::hypot(static_cast<double>(g.vx), static_cast<double>(g.vy));  // wire steps
      int off = std::abs(int{g.heading} - int{h});
      off = std::min(off, kHeadingSteps - off);
      k.heading = given_speed < 4 || off <= tolerance ? h : g.heading;
    }
    out.agents.push_back(k);  // k == b is coded held, which decodes the same
  }
  return out;
}

TEST(Snapshot, FullSnapshotsRoundTrip) {
  Rng r(1);
  for (size_t n : {0, 1, 2, 50, 3000}) {
    const View t = random_view(r, 100, n, 0, n % 2 ? 1000 : 0);
    const auto enc = encode_snapshot(kQ, nullptr, t, 123456789);
    EXPECT_EQ(enc.baseline_tick, kNoTick);
    EXPECT_EQ(enc.agents, n);
    ASSERT_GE(enc.parts.size(), 1u);
    const View got = decode_all(kQ, nullptr, enc, 1100);
    EXPECT_EQ(got.tick, t.tick);
    EXPECT_EQ(got.agents, t.agents) << n;  // a full snapshot carries everything as given
  }
}

TEST(Snapshot, DeltasRoundTripOverManyGenerations) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    Rng r(100 + seed);
    // Ticks start just below the wrap so some deltas cross it.
    View base = random_view(r, 0xFFFFFFF0u - static_cast<uint32_t>(seed), 800, 0,
                            static_cast<uint32_t>(seed % 3));
    for (int gen = 0; gen < 12; ++gen) {
      const auto dticks = static_cast<uint32_t>(r.uniform(1, 8));
      const View target = evolve(r, base, dticks, kQ);
      const size_t max_part = gen % 3 == 0 ? 300 : 1100;
      const auto enc = encode_snapshot(kQ, &base, target, 42, EncodeOptions{max_part});
      EXPECT_EQ(enc.baseline_tick, base.tick);
      const View got = decode_all(kQ, &base, enc, max_part);
      ASSERT_EQ(got.agents, expected_view(kQ, &base, target, 128).agents)
          << "seed " << seed << " gen " << gen;
      base = got;  // as a server does: the next baseline is what the client decoded
    }
  }
}

TEST(Snapshot, RandomBaselinesAgainstUnrelatedTargets) {
  Rng r(7);
  for (int i = 0; i < 20; ++i) {
    const View base =
        random_view(r, static_cast<uint32_t>(r.uniform(0, 1000)), r.uniform(0, 300), 0, 5);
    const View target = random_view(r, base.tick + static_cast<uint32_t>(r.uniform(0, 100000)),
                                    r.uniform(0, 300), 0, 5);
    const uint16_t tolerance = i % 2 == 0 ? 128 : 0;
    EncodeOptions o;
    o.heading_tolerance = tolerance;
    const auto enc = encode_snapshot(kQ, &base, target, 0, o);
    EXPECT_EQ(decode_all(kQ, &base, enc, 1100).agents,
              expected_view(kQ, &base, target, tolerance).agents);
  }
}

// A server's stream: a float world walks and turns, quantized every 2 ticks, each snapshot
// encoded against the previous one as decoded. Positions stay within half a centimetre of the
// truth, velocities are exactly the derived ones, and the derived velocities follow the truth.
TEST(Snapshot, ChainedDeltasOfAWalkingWorldStayExact) {
  std::mt19937 g(31);
  std::uniform_real_distribution<float> ux(kQ.min_x + 5, kQ.max_x - 5),
      uy(kQ.min_y + 5, kQ.max_y - 5);
  std::uniform_real_distribution<float> uv(-1.5f, 1.5f), ut(-2.0f, 2.0f);
  struct Walker {
    float x, y, vx, vy, turn;
  };
  std::vector<Walker> w(2000);
  for (auto& a : w) a = {ux(g), uy(g), uv(g), uv(g), ut(g)};
  auto quantized = [&](uint32_t tick) {
    View v;
    v.tick = tick;
    for (size_t i = 0; i < w.size(); ++i) {
      v.agents.push_back(kQ.quantize(static_cast<uint32_t>(i + 1), w[i].x, w[i].y, w[i].vx, w[i].vy,
                                     NAN, WireKind::Virtual, 1, 0, 0));
    }
    return v;
  };
  const float dt = 1.0f / 60;
  View decoded = *encode_snapshot(kQ, nullptr, quantized(0), 0).view;
  double err2 = 0;
  size_t n = 0;
  for (uint32_t tick = 2; tick <= 600; tick += 2) {
    for (int s = 0; s < 2; ++s) {
      for (auto& a : w) {
        const float c = std::cos(a.turn * dt), sn = std::sin(a.turn * dt);
        const float vx = a.vx * c - a.vy * sn, vy = a.vx * sn + a.vy * c;
        a.vx = vx;
        a.vy = vy;
        a.x += a.vx * dt;
        a.y += a.vy * dt;
        if (a.x < kQ.min_x + 1 || a.x > kQ.max_x - 1) a.vx = -a.vx;
        if (a.y < kQ.min_y + 1 || a.y > kQ.max_y - 1) a.vy = -a.vy;
      }
    }
    const View target = quantized(tick);
    const auto enc = encode_snapshot(kQ, &decoded, target, tick);
    const View got = decode_all(kQ, &decoded, enc, 1100);
    ASSERT_EQ(got.agents, expected_view(kQ, &decoded, target, 128).agents) << tick;
    ASSERT_EQ(got.agents.size(), w.size());
    for (size_t i = 0; i < w.size(); ++i) {
      ASSERT_LE(std::fabs(kQ.x_of(got.agents[i]) - w[i].x), 0.005f + 1e-4f);
      ASSERT_LE(std::fabs(kQ.y_of(got.agents[i]) - w[i].y), 0.005f + 1e-4f);
      if (tick > 60) {
        const double ex = Quantization::vx_of(got.agents[i]) - w[i].vx;
        const double ey = Quantization::vy_of(got.agents[i]) - w[i].vy;
        err2 += ex * ex + ey * ey;
        ++n;
      }
    }
    decoded = got;
  }
  // 1 cm positions 1/30 s apart measure a velocity to ±0.3 m/s; the filter brings the error
  // well under that (a turning walker's true velocity changes by up to 0.1 m/s a snapshot).
  EXPECT_LT(std::sqrt(err2 / static_cast<double>(n)), 0.15);
}

TEST(Snapshot, AgentsGivenTheBaselineStateAreHeldWithTheirVelocity) {
  // A server holds an agent (interest management) by giving the baseline's state again: the
  // client keeps it exactly, velocity included, instead of deriving a velocity of zero.
  View base;
  base.tick = 100;
  AgentState a;
  a.id = 3;
  a.x = 1000;
  a.y = 2000;
  a.vx = 50;
  a.vy = -20;
  a.heading = heading_of(50, -20);
  base.agents = {a};
  View target = base;
  target.tick = 104;
  const auto held = encode_snapshot(kQ, &base, target, 0);
  EXPECT_EQ(decode_all(kQ, &base, held, 1100).agents, base.agents);
  // The same agent given as standing still where it was: now its velocity is derived (most
  // of the way to zero: 4 ticks at 60 Hz give the filter a gain of 120² / (120² + 60²) = 4/5).
  target.agents[0].vx = 0;
  target.agents[0].vy = 0;
  const View got = decode_all(kQ, &base, encode_snapshot(kQ, &base, target, 0), 1100);
  ASSERT_EQ(got.agents.size(), 1u);
  EXPECT_EQ(got.agents[0].x, 1000);
  EXPECT_EQ(got.agents[0].vx, derived_ref(50, 0, 4, 60));
  EXPECT_EQ(got.agents[0].vx, 10);  // 50 − 50 · 4/5
  EXPECT_EQ(got.agents[0].vy, -4);  // −20 + 20 · 4/5
}

TEST(Snapshot, AnAgentAtRestIsHeldOnceItsVelocityHasSettled) {
  View base;
  base.tick = 10;
  AgentState a;
  a.id = 1;
  a.x = 500;
  a.y = 500;
  a.vx = 40;
  a.heading = 0;
  base.agents = {a};
  View still = base;
  still.agents[0].vx = 0;  // given at rest at the same place
  size_t settled_at = 0;
  for (int i = 1; i <= 20 && settled_at == 0; ++i) {
    still.tick = base.tick + 2;
    const auto enc = encode_snapshot(kQ, &base, still, 0);
    const View got = decode_all(kQ, &base, enc, 1100);
    ASSERT_EQ(got.agents.size(), 1u);
    EXPECT_EQ(got.agents[0].x, 500);
    if (got.agents[0].vx == 0 && got.agents[0].vy == 0) settled_at = static_cast<size_t>(i);
    View next = got;
    next.tick = still.tick;
    base = next;
  }
  ASSERT_GT(settled_at, 0u);  // the filter reaches zero (alpha 1/2 never sticks at ±1)
  // Settled, the agent codes as held: a couple of bits, not two residuals and a heading.
  still.tick = base.tick + 2;
  View many_base = base, many = still;
  for (uint32_t id = 2; id <= 2000; ++id) {
    AgentState b = base.agents[0];
    b.id = id;
    many_base.agents.push_back(b);
    many.agents.push_back({b.id, b.x, b.y, 1, 0, b.heading});  // a velocity, but no move
  }
  const auto enc = encode_snapshot(kQ, &many_base, many, 0);
  EXPECT_EQ(decode_all(kQ, &many_base, enc, 1100).agents, many_base.agents);
  EXPECT_LT(enc.payload_bits, 2000u / 4);
}

TEST(Snapshot, HeadingToleranceZeroSendsEveryHeadingAsGiven) {
  Rng r(33);
  View base = random_view(r, 10, 1000, 0, 1);
  View target = evolve(r, base, 2, kQ);
  EncodeOptions exact;
  exact.heading_tolerance = 0;
  const auto enc = encode_snapshot(kQ, &base, target, 0, exact);
  const View got = decode_all(kQ, &base, enc, 1100);
  ASSERT_EQ(got.agents.size(), target.agents.size());
  size_t derived_differs = 0;
  for (size_t i = 0; i < got.agents.size(); ++i) {
    const AgentState& t = target.agents[i];
    const AgentState& d = got.agents[i];
    EXPECT_EQ(d.x, t.x);
    EXPECT_EQ(d.y, t.y);
    const bool slow = std::hypot(static_cast<double>(t.vx), static_cast<double>(t.vy)) < 4;
    if (!slow || (d.vx == 0 && d.vy == 0) || (t.flags & kFlagHeadingFree) != 0) {
      EXPECT_EQ(d.heading, t.heading) << t.id;
    }
    if (d.vx != t.vx || d.vy != t.vy) ++derived_differs;
  }
  EXPECT_GT(derived_differs, 0u);  // the velocities are derived, not sent
  // The default tolerance is cheaper.
  EXPECT_LT(encode_snapshot(kQ, &base, target, 0).payload_bits, enc.payload_bits);
}

TEST(Snapshot, HeldAgentsAndEmptyTargetsAreCheap) {
  Rng r(9);
  View base = random_view(r, 10, 5000, 0, 0);
  View same = base;
  same.tick = 12;
  const auto held = encode_snapshot(kQ, &base, same, 0);
  EXPECT_EQ(decode_all(kQ, &base, held, 1100).agents, same.agents);
  EXPECT_LT(held.payload_bits, 5000u / 4);  // well under a bit per agent
  View empty;
  empty.tick = 13;
  const auto gone = encode_snapshot(kQ, &base, empty, 0);
  ASSERT_EQ(gone.parts.size(), 1u);
  EXPECT_TRUE(decode_all(kQ, &base, gone, 1100).agents.empty());
  const auto nothing = encode_snapshot(kQ, nullptr, empty, 0);
  ASSERT_EQ(nothing.parts.size(), 1u);
  auto h = parse_part_header(nothing.parts[0]);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->id_lo, 0u);
  EXPECT_EQ(h->id_hi, kNoAgent);
}

TEST(DeriveVelocity, MatchesTheDefinition) {
  std::mt19937 g(35);
  for (int i = 0; i < 200000; ++i) {
    const auto v = static_cast<int16_t>(static_cast<int>(g() % 65536) - 32768);
    const int64_t d = static_cast<int64_t>(g() % 131071) - 65535;
    const auto ticks = static_cast<uint32_t>(i % 3 == 0 ? g() : 1 + g() % 64);
    const auto rate = static_cast<uint16_t>(i % 5 == 0 ? 1 + g() % 65535 : 1 + g() % 1000);
    ASSERT_EQ(derive_velocity(v, static_cast<int32_t>(d), ticks, rate),
              derived_ref(v, d, ticks, rate))
        << v << " " << d << " " << ticks << " " << rate;
  }
  // 60 Hz, 2 ticks: a = 60² / (60² + 60²) = 1/2 and m = 15 · d.
  EXPECT_EQ(derive_velocity(0, 3, 2, 60), 23);  // 45 / 2 = 22.5: halves away from zero
  EXPECT_EQ(derive_velocity(0, -3, 2, 60), -23);
  EXPECT_EQ(derive_velocity(1, 0, 2, 60), 0);                 // −0.5 → −1: settles at zero
  EXPECT_EQ(derive_velocity(65, 4, 2, 60), 62);               // (60 − 65) / 2 = −2.5 → −3
  EXPECT_EQ(derive_velocity(-7, 0, 0, 60), -7);               // no time: the baseline's
  EXPECT_EQ(derive_velocity(0, 5, 4, 60), 30);                // m = 38 (37.5 up), a = 4/5: 30.4
  EXPECT_EQ(derive_velocity(32767, 65535, 1, 60000), 32767);  // clamped
  EXPECT_EQ(derive_velocity(-32768, -65535, 1, 60000), -32768);
  EXPECT_EQ(derive_velocity(0, 1 << 30, 1, 60), derive_velocity(0, 65535, 1, 60));
}

TEST(Snapshot, PartsTileTheIdSpaceAndRespectTheSize) {
  Rng r(11);
  const View t = random_view(r, 5, 4000, 1000, 3);
  for (size_t max : {200, 400, 1100}) {
    const auto enc = encode_snapshot(kQ, nullptr, t, 0, EncodeOptions{max});
    uint64_t next = 0;
    for (size_t i = 0; i < enc.parts.size(); ++i) {
      EXPECT_LE(enc.parts[i].size(), max);
      auto h = parse_part_header(enc.parts[i]);
      ASSERT_TRUE(h.has_value());
      EXPECT_EQ(h->index, i);
      EXPECT_EQ(h->count, enc.parts.size());
      EXPECT_EQ(h->id_lo, next);
      next = uint64_t{h->id_hi} + 1;
    }
    EXPECT_EQ(next, 1ull << 32);
    EXPECT_EQ(enc.bytes(), [&] {
      size_t n = 0;
      for (auto& p : enc.parts) n += p.size();
      return n;
    }());
  }
}

TEST(Snapshot, MoreThan255PartsWorthGoesIntoAnOversizedLastPart) {
  Rng r(12);
  const View t = random_view(r, 5, 4000, 0, 3);
  const auto enc = encode_snapshot(kQ, nullptr, t, 0, EncodeOptions{100});
  ASSERT_EQ(enc.parts.size(), 255u);
  for (size_t i = 0; i + 1 < enc.parts.size(); ++i) EXPECT_LE(enc.parts[i].size(), 100u);
  EXPECT_GT(enc.parts.back().size(), 100u);
  EXPECT_EQ(decode_all(kQ, nullptr, enc, SIZE_MAX).agents, t.agents);
}

TEST(Snapshot, EncodingIsAPureFunctionOfItsInputs) {
  Rng r(13);
  const View base = random_view(r, 1, 500, 0, 2);
  const View target = evolve(r, base, 2, kQ);
  const auto a = encode_snapshot(kQ, &base, target, 99);
  const auto b = encode_snapshot(kQ, &base, target, 99);
  EXPECT_EQ(a.parts, b.parts);
  ASSERT_TRUE(a.view && b.view);
  EXPECT_EQ(a.view->agents, b.view->agents);
}

TEST(Snapshot, BaselineMismatchIsNoBaseline) {
  Rng r(15);
  const View base = random_view(r, 100, 50, 0, 0);
  const View target = evolve(r, base, 2, kQ);
  const auto enc = encode_snapshot(kQ, &base, target, 0);
  View other = base;
  other.tick = 99;
  EXPECT_EQ(decode_part(kQ, &other, enc.parts[0]).error(), Drop::NoBaseline);
  EXPECT_EQ(decode_part(kQ, nullptr, enc.parts[0]).error(), Drop::NoBaseline);
  // A full snapshot ignores whatever baseline the receiver holds.
  const auto full = encode_snapshot(kQ, nullptr, target, 0);
  EXPECT_TRUE(decode_part(kQ, &other, full.parts[0]).has_value());
}

TEST(Snapshot, AssembleRefusesMissingDuplicateAndOverlappingParts) {
  Rng r(17);
  const View t = random_view(r, 5, 2000, 0, 0);
  const auto enc = encode_snapshot(kQ, nullptr, t, 0, EncodeOptions{500});
  ASSERT_GE(enc.parts.size(), 3u);
  std::vector<DecodedPart> parts;
  for (const auto& p : enc.parts) parts.push_back(*decode_part(kQ, nullptr, p));
  EXPECT_TRUE(assemble(parts).has_value());
  EXPECT_EQ(assemble({}).error(), Drop::BadValue);
  auto missing = parts;
  missing.erase(missing.begin() + 1);
  EXPECT_EQ(assemble(missing).error(), Drop::BadValue);
  auto dup = parts;
  dup[1] = dup[0];
  EXPECT_EQ(assemble(dup).error(), Drop::BadValue);
  auto overlap = parts;
  overlap[1].header.id_lo -= 1;
  EXPECT_EQ(assemble(overlap).error(), Drop::BadValue);
  auto gap = parts;
  gap[1].header.id_lo += 1;
  EXPECT_EQ(assemble(gap).error(), Drop::BadValue);
  auto other_tick = parts;
  other_tick[2].header.tick += 1;
  EXPECT_EQ(assemble(other_tick).error(), Drop::BadValue);
  auto extra = parts;
  extra.push_back(parts[0]);
  EXPECT_EQ(assemble(extra).error(), Drop::BadValue);
}

TEST(Snapshot, TruncatedAndCorruptedPartsAreDropped) {
  Rng r(19);
  const View base = random_view(r, 100, 400, 0, 1);
  const View target = evolve(r, base, 2, kQ);
  const auto enc = encode_snapshot(kQ, &base, target, 0);
  size_t detected = 0, flips = 0;
  for (const auto& part : enc.parts) {
    for (size_t n = 0; n < part.size(); ++n) {
      auto d = decode_part(kQ, &base, std::span(part).first(n));
      ASSERT_FALSE(d.has_value()) << "cut at " << n;
      EXPECT_TRUE(d.error() == Drop::Truncated || d.error() == Drop::BadValue);
    }
    for (int i = 0; i < 400; ++i) {
      auto bad = part;
      const size_t at = static_cast<size_t>(r.uniform(26, static_cast<int64_t>(part.size()) - 1));
      bad[at] ^= static_cast<uint8_t>(1u << r.uniform(0, 7));
      ++flips;
      auto d = decode_part(kQ, &base, bad);  // must not crash; most flips are detected
      if (!d || d->agents != in_range(*enc.view, d->header.id_lo, d->header.id_hi)) ++detected;
      auto extra = part;
      extra.push_back(static_cast<uint8_t>(r.uniform(0, 255)));
      EXPECT_FALSE(decode_part(kQ, &base, extra).has_value());
    }
  }
  EXPECT_EQ(detected, flips);  // a flipped body bit never decodes to the same agents
  std::vector<uint8_t> junk(600);
  for (int i = 0; i < 2000; ++i) {
    for (auto& b : junk) b = static_cast<uint8_t>(r.uniform(0, 255));
    junk[24] = 0;  // a plausible header: index 0 of 1, whole id range
    junk[25] = 1;
    (void)decode_part(kQ, &base, junk);
    (void)decode_part(kQ, nullptr, junk);
  }
}

TEST(Quantize, PositionsWithinHalfACentimetreOfTheTruth) {
  std::mt19937 g(21);
  std::uniform_real_distribution<float> ux(kQ.min_x, kQ.max_x), uy(kQ.min_y, kQ.max_y);
  for (int i = 0; i < 100000; ++i) {
    const float x = ux(g), y = uy(g);
    const AgentState a = kQ.quantize(1, x, y, 0, 0, NAN, WireKind::Virtual, 0, 0);
    ASSERT_LE(std::fabs(kQ.x_of(a) - x), 0.005f + 1e-5f);
    ASSERT_LE(std::fabs(kQ.y_of(a) - y), 0.005f + 1e-5f);
  }
  const AgentState lo = kQ.quantize(1, -1000, -1000, 0, 0, NAN, WireKind::Virtual, 0, 0);
  EXPECT_EQ(lo.x, 0);
  EXPECT_EQ(lo.y, 0);
  const AgentState hi = kQ.quantize(1, 1000, NAN, 0, 0, NAN, WireKind::Virtual, 0, 0);
  EXPECT_EQ(hi.x, 8000);
  EXPECT_EQ(hi.y, 0);
}

TEST(Quantize, VelocitiesHeadingsAndAttributes) {
  const AgentState a =
      kQ.quantize(7, 0, 0, 1.25f, -0.5f, NAN, WireKind::Tracked, 3, kFlagLeader, 77);
  EXPECT_EQ(a.id, 7u);
  EXPECT_EQ(a.vx, 63);  // 1.25 m/s × 50 = 62.5: halves round away from zero
  EXPECT_EQ(a.vy, -25);
  EXPECT_EQ(a.heading, heading_of(63, -25));
  EXPECT_EQ(a.kind, 1);
  EXPECT_EQ(a.team, 3);
  EXPECT_EQ(a.flags, kFlagLeader);
  EXPECT_NEAR(Quantization::vx_of(a), 1.26f, 1e-6f);
  const AgentState still = kQ.quantize(7, 0, 0, 0.001f, 0, NAN, WireKind::Virtual, 0, 0, 77);
  EXPECT_EQ(still.heading, 77);  // zero quantized velocity: the fallback
  const AgentState turned = kQ.quantize(7, 0, 0, 0, 0, -std::numbers::pi_v<float> / 2,
                                        WireKind::Virtual, 0, kFlagHeadingFree);
  EXPECT_EQ(turned.heading, 768);
  EXPECT_NEAR(Quantization::heading_rad_of(turned), 1.5f * std::numbers::pi_v<float>, 1e-5f);
  const AgentState fast = kQ.quantize(7, 0, 0, 1e9f, -1e9f, NAN, WireKind::Virtual, 0, 0);
  EXPECT_EQ(fast.vx, 32767);
  EXPECT_EQ(fast.vy, -32767);
}

TEST(Quantize, Validity) {
  EXPECT_TRUE(kQ.valid());
  EXPECT_FALSE((Quantization{0, 0, 0, 1, 60}.valid()));
  EXPECT_FALSE((Quantization{0, 0, 1, 1, 0}.valid()));
  EXPECT_FALSE((Quantization{0, 0, 655.4f, 1, 60}.valid()));
  EXPECT_TRUE((Quantization{0, 0, 655.35f, 1, 60}.valid()));
  EXPECT_FALSE((Quantization{0, 0, NAN, 1, 60}.valid()));
}

TEST(Heading, WithinOneStepOfTheTrueAngleEverywhere) {
  const double step = 2 * std::numbers::pi / kHeadingSteps;
  auto check = [&](int vx, int vy) {
    const uint16_t h = heading_of(static_cast<int16_t>(vx), static_cast<int16_t>(vy));
    ASSERT_LT(h, kHeadingSteps);
    double truth = std::atan2(vy, vx) / step;
    if (truth < 0) truth += kHeadingSteps;
    double err = std::fabs(h - truth);
    err = std::min(err, kHeadingSteps - err);
    ASSERT_LE(err, 1.0) << vx << "," << vy << " -> " << h << " vs " << truth;
  };
  for (int vx = -300; vx <= 300; ++vx) {
    for (int vy = -300; vy <= 300; ++vy) {
      if (vx != 0 || vy != 0) check(vx, vy);
    }
  }
  std::mt19937 g(23);
  std::uniform_int_distribution<int> u(-32768, 32767);
  for (int i = 0; i < 200000; ++i) {
    const int vx = u(g), vy = u(g);
    if (vx != 0 || vy != 0) check(vx, vy);
  }
  EXPECT_EQ(heading_of(1, 0), 0);
  EXPECT_EQ(heading_of(0, 1), 256);
  EXPECT_EQ(heading_of(-1, 0), 512);
  EXPECT_EQ(heading_of(0, -1), 768);
  EXPECT_EQ(heading_of(5, 5), 128);
  EXPECT_EQ(heading_of(-32768, -32768), 640);
}

TEST(Predict, MatchesTheRoundedDisplacement) {
  std::mt19937 g(25);
  for (int i = 0; i < 100000; ++i) {
    const auto p = static_cast<uint16_t>(g() % 65536);
    const auto v = static_cast<int16_t>(static_cast<int>(g() % 65536) - 32768);
    const auto ticks = static_cast<uint32_t>(i % 2 ? g() % 300 : g());
    const uint16_t rate = static_cast<uint16_t>(1 + g() % 240);
    // Reference in long double: exact for these magnitudes except at exact halves, which the
    // integer formula rounds away from zero.
    const long double d = 2.0L * v * ticks / rate;
    const long double moved = p + (d < 0 ? -std::floor(-d + 0.5L) : std::floor(d + 0.5L));
    const auto want = static_cast<uint16_t>(std::clamp<long double>(moved, 0, 65535));
    ASSERT_EQ(predict_position(p, v, ticks, rate), want) << p << " " << v << " " << ticks;
  }
  EXPECT_EQ(predict_position(100, 1, 15, 60), 101);  // 0.5 cm rounds away from zero
  EXPECT_EQ(predict_position(100, -1, 15, 60), 99);
  EXPECT_EQ(predict_position(100, 50, 60, 60), 200);  // 1 m/s for 1 s
  EXPECT_EQ(predict_position(10, -32768, 600, 60), 0);
  EXPECT_EQ(predict_position(65000, 32767, 600, 60), 65535);
}

}  // namespace
}  // namespace throng::protocol
