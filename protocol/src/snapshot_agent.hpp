#pragma once
// The coding of one agent (SPEC.md §5.8), written once for both directions: `C` is either the
// encoding side (each call codes the value given and returns it) or the decoding side (each call
// ignores the value given and returns the decoded one). The functions assign what the calls
// return, so encoder and decoder cannot drift apart. The decoding side records out-of-range
// values in `c.bad` instead of producing an invalid state.

#include <algorithm>
#include <array>
#include <cstdint>

#include "motion.hpp"
#include "snapshot_model.hpp"

namespace throng::protocol {

struct EncodeSide {
  rc::Encoder& e;
  bool bad = false;
  uint32_t bit(rc::Prob& p, bool b) {
    e.bit(p, b ? 1u : 0u);
    return b ? 1u : 0u;
  }
  uint32_t value(ValueModel& m, uint32_t v) {
    encode_value(e, m, v);
    return v;
  }
  int32_t svalue(ValueModel& m, int32_t v) {
    encode_signed(e, m, v);
    return v;
  }
  uint32_t direct(uint32_t v, int n) {
    e.direct(v, n);
    return v;
  }
};

struct DecodeSide {
  rc::Decoder& d;
  bool bad = false;
  uint32_t bit(rc::Prob& p, bool) { return d.bit(p); }
  uint32_t value(ValueModel& m, uint32_t) { return decode_value(d, m); }
  int32_t svalue(ValueModel& m, int32_t) { return decode_signed(d, m); }
  uint32_t direct(uint32_t, int n) { return d.direct(n); }
};

template <class T>
T checked(bool& bad, int64_t v, int64_t lo, int64_t hi) {
  if (v < lo || v > hi) {
    bad = true;
    return static_cast<T>(std::clamp(v, lo, hi));
  }
  return static_cast<T>(v);
}

template <class C>
void code_attrs(C& c, PartModels& m, AgentState& t) {
  t.kind = checked<uint8_t>(c.bad, c.value(m.kind, t.kind), 0, kMaxWireKind);
  t.team = checked<uint8_t>(c.bad, c.value(m.team, t.team), 0, 255);
  t.flags = checked<uint8_t>(c.bad, c.value(m.flags, t.flags), 0, kKnownFlags);
}

// Heading: one bit when it is the velocity's own (the common case); else 10 direct bits (an
// add, or a kept agent whose velocity's heading the encoder found too far off: rare, and too
// varied for an adaptive model to learn in one part), or, for a kept agent with a heading of
// its own or at rest, a delta from the baseline's heading (small: headings turn gradually).
template <class C>
void code_heading(C& c, PartModels& m, const AgentState* base, AgentState& t) {
  bool has_derived = false;
  if ((t.flags & kFlagHeadingFree) == 0 && (t.vx != 0 || t.vy != 0)) {
    const uint16_t h = heading_of(t.vx, t.vy);
    if (c.bit(m.derived[base ? 1 : 0], t.heading == h) != 0) {
      t.heading = h;
      return;
    }
    has_derived = true;
  }
  if (base != nullptr && !has_derived) {
    int32_t d = (t.heading - base->heading) & (kHeadingSteps - 1);
    if (d >= kHeadingSteps / 2) d -= kHeadingSteps;
    d = checked<int32_t>(c.bad, c.svalue(m.dheading, d), -kHeadingSteps / 2, kHeadingSteps / 2 - 1);
    t.heading = static_cast<uint16_t>((base->heading + d) & (kHeadingSteps - 1));
  } else {
    t.heading = static_cast<uint16_t>(c.direct(t.heading, kHeadingBits));
  }
}

// An agent the baseline does not have. `first_id` is the smallest id it may have (one past the
// previous item), `last_id` the largest (below the next baseline agent, or the part's id_hi).
template <class C>
void code_add(C& c, PartModels& m, PartContext& ctx, const WireLimits& l, uint32_t first_id,
              uint32_t last_id, AgentState& t) {
  const uint32_t gap = c.value(m.gap, t.id - first_id);
  t.id = checked<uint32_t>(c.bad, int64_t{first_id} + gap, first_id, last_id);
  const bool same = t.kind == ctx.prev.kind && t.team == ctx.prev.team && t.flags == ctx.prev.flags;
  if (c.bit(m.same_attrs, same) != 0) {
    t.kind = ctx.prev.kind;
    t.team = ctx.prev.team;
    t.flags = ctx.prev.flags;
  } else {
    code_attrs(c, m, t);
  }
  t.vx = checked<int16_t>(c.bad, c.svalue(m.vx, t.vx), INT16_MIN, INT16_MAX);
  t.vy = checked<int16_t>(c.bad, c.svalue(m.vy, t.vy), INT16_MIN, INT16_MAX);
  t.x = checked<uint16_t>(c.bad, c.direct(t.x, l.x_bits), 0, l.max_x);
  t.y = checked<uint16_t>(c.bad, c.direct(t.y, l.y_bits), 0, l.max_y);
  code_heading(c, m, nullptr, t);
  t.reserved = 0;
  ctx.prev_add = true;
  ctx.prev = t;
}

// A position residual's model and sign (SPEC.md §5.8). The rounding of the prediction hides
// where the exact prediction lay between whole centimetres; a prediction that fell near a half
// is about as likely to be one off on its side as right, one that fell near a whole centimetre
// is likely right. So the residual is coded in a context for |remainder| (kFractionBuckets
// buckets over 0 … ½ cm) with its sign flipped when the exact prediction was below the rounded
// one; an agent at rest in the baseline has a context of its own (0).
struct ResidualContext {
  size_t model = 0;
  bool flip = false;
};
inline ResidualContext residual_context(const Prediction& pr, bool at_rest, int64_t rate) {
  if (at_rest) return {};
  const int64_t a = (pr.remainder < 0 ? -pr.remainder : pr.remainder) * 2 * kFractionBuckets;
  size_t bucket = 0;  // ⌊a / rate⌋ capped at kFractionBuckets − 1, without a division
  while (bucket + 1 < kFractionBuckets && a >= static_cast<int64_t>(bucket + 1) * rate) ++bucket;
  return {1 + bucket, pr.remainder < 0};
}

// Codes `residual` (encoding) or returns the decoded one, which must put the coordinate in
// lo … hi.
template <class C>
int32_t code_residual(C& c, std::array<ValueModel, kResidualContexts>& models, const Prediction& pr,
                      const ResidualContext& rc, int64_t residual, int64_t hi) {
  const int64_t sent =
      c.svalue(models[rc.model], static_cast<int32_t>(rc.flip ? -residual : residual));
  return checked<int32_t>(c.bad, int64_t{pr.p} + (rc.flip ? -sent : sent), 0, hi) - pr.p;
}

// The encoder's choice of heading for a kept agent (any choice decodes; this one spends bits
// only where they show). An agent with a heading of its own, or whose derived velocity is zero,
// keeps the heading it was given. Otherwise it gets its derived velocity's heading (one bit)
// unless it was given as moving (kCorrectedSpeed or faster) and that heading is more than
// `tolerance` steps off the given one: then the given heading (10 bits). Agents given as
// (nearly) at rest are not corrected: their direction is noise, and correcting it would cost
// more than all the moving agents' headings.
inline constexpr int64_t kCorrectedSpeed = 4;  // wire steps: 0.08 m/s
inline uint16_t kept_heading(const AgentState& t, const AgentState& given, uint16_t tolerance) {
  if ((t.flags & kFlagHeadingFree) != 0 || (t.vx == 0 && t.vy == 0)) return given.heading;
  const uint16_t h = heading_of(t.vx, t.vy);
  const int64_t speed2 = int64_t{given.vx} * given.vx + int64_t{given.vy} * given.vy;
  if (speed2 < kCorrectedSpeed * kCorrectedSpeed) return h;
  const int d = (given.heading - h) & (kHeadingSteps - 1);
  return std::min(d, kHeadingSteps - d) <= tolerance ? h : given.heading;
}

// What a kept, not held agent decodes as (SPEC.md §5.8): the given target's attributes and
// position, the velocity derived from the baseline's and the displacement, the heading as
// kept_heading chooses. `b` and `target` legal.
inline AgentState kept_state(const Motion& mo, const AgentState& b, const AgentState& target,
                             uint16_t heading_tolerance) {
  AgentState t = target;
  t.vx = mo.derive(b.vx, int32_t{t.x} - b.x);
  t.vy = mo.derive(b.vy, int32_t{t.y} - b.y);
  t.heading = kept_heading(t, target, heading_tolerance);
  t.reserved = 0;
  return t;
}

// A baseline agent the target keeps: held (exactly the baseline, not even moved by its
// velocity) or its position coded as residuals against the position the baseline's velocity
// predicts; its velocity is then derived, not sent. Encoding: `t` is kept_state(...) and `held`
// says whether to send the held bit instead; decoding ignores both.
template <class C>
void code_kept(C& c, PartModels& m, PartContext& ctx, const WireLimits& l, const Motion& mo,
               const AgentState& b, AgentState& t, bool held) {
  t.id = b.id;
  ctx.prev_add = false;
  if (c.bit(m.held[ctx.prev_held ? 1 : 0], held) != 0) {
    t = b;
    ctx.prev_held = true;
    ctx.prev = t;
    return;
  }
  ctx.prev_held = false;
  const bool changed = t.kind != b.kind || t.team != b.team || t.flags != b.flags;
  if (c.bit(m.attrs_changed, changed) != 0) {
    code_attrs(c, m, t);
  } else {
    t.kind = b.kind;
    t.team = b.team;
    t.flags = b.flags;
  }
  const bool at_rest = b.vx == 0 && b.vy == 0;
  const Prediction px = mo.predict(b.x, b.vx);
  const Prediction py = mo.predict(b.y, b.vy);
  const int32_t dx = code_residual(c, m.dx, px, residual_context(px, at_rest, mo.rate()),
                                   int64_t{t.x} - px.p, l.max_x);
  t.x = static_cast<uint16_t>(px.p + dx);
  const int32_t dy = code_residual(c, m.dy, py, residual_context(py, at_rest, mo.rate()),
                                   int64_t{t.y} - py.p, l.max_y);
  t.y = static_cast<uint16_t>(py.p + dy);
  t.vx = mo.derive(b.vx, int32_t{t.x} - b.x);
  t.vy = mo.derive(b.vy, int32_t{t.y} - b.y);
  code_heading(c, m, &b, t);
  t.reserved = 0;
  ctx.prev = t;
}

}  // namespace throng::protocol
