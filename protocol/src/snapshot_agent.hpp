#pragma once
// The coding of one agent (SPEC.md §5.8), written once for both directions: `C` is either the
// encoding side (each call codes the value given and returns it) or the decoding side (each call
// ignores the value given and returns the decoded one). The functions assign what the calls
// return, so encoder and decoder cannot drift apart. The decoding side records out-of-range
// values in `c.bad` instead of producing an invalid state.

#include <algorithm>
#include <cstdlib>

#include "snapshot_model.hpp"

namespace throng::protocol {

struct EncodeSide {
  rc::Encoder& e;
  bool bad = false;
  uint32_t bit(uint16_t& p, bool b) {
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
  uint32_t bit(uint16_t& p, bool) { return d.bit(p); }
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

// 0, 1 or 2 for a residual of magnitude 0, 1, ≥ 2 (any int32, garbage included).
inline size_t residual_context(int32_t v) {
  return static_cast<size_t>(std::min<int64_t>(std::abs(int64_t{v}), 2));
}

template <class C>
void code_attrs(C& c, PartModels& m, AgentState& t) {
  t.kind = checked<uint8_t>(c.bad, c.value(m.kind, t.kind), 0, kMaxWireKind);
  t.team = checked<uint8_t>(c.bad, c.value(m.team, t.team), 0, 255);
  t.flags = checked<uint8_t>(c.bad, c.value(m.flags, t.flags), 0, kKnownFlags);
}

// Heading: one bit when it is the velocity's own (the common case), else explicit — a delta
// from the baseline's heading for kept agents, 10 direct bits for adds.
template <class C>
void code_heading(C& c, PartModels& m, const AgentState* base, AgentState& t) {
  if ((t.flags & kFlagHeadingFree) == 0 && (t.vx != 0 || t.vy != 0)) {
    const uint16_t h = heading_of(t.vx, t.vy);
    if (c.bit(m.derived[base ? 1 : 0], t.heading == h) != 0) {
      t.heading = h;
      return;
    }
  }
  if (base != nullptr) {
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

// A baseline agent the target keeps: held (unchanged, not even moved by its velocity) or coded
// as residuals against the baseline and the position it predicts.
template <class C>
void code_kept(C& c, PartModels& m, PartContext& ctx, const WireLimits& l, uint32_t dticks,
               uint16_t tick_rate, const AgentState& b, AgentState& t) {
  t.id = b.id;
  ctx.prev_add = false;
  if (c.bit(m.held[ctx.prev_held ? 1 : 0], t == b) != 0) {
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
  const int32_t dvx = c.svalue(m.dvx[ctx.prev_dvx != 0 ? 1 : 0], t.vx - b.vx);
  t.vx = checked<int16_t>(c.bad, int64_t{b.vx} + dvx, INT16_MIN, INT16_MAX);
  const int32_t dvy = c.svalue(m.dvy[dvx != 0 ? 1 : 0], t.vy - b.vy);
  t.vy = checked<int16_t>(c.bad, int64_t{b.vy} + dvy, INT16_MIN, INT16_MAX);
  const uint16_t px = predict_position(b.x, b.vx, dticks, tick_rate);
  const uint16_t py = predict_position(b.y, b.vy, dticks, tick_rate);
  const int32_t dx = c.svalue(m.dx[residual_context(dvx)], t.x - px);
  t.x = checked<uint16_t>(c.bad, int64_t{px} + dx, 0, l.max_x);
  const int32_t dy = c.svalue(m.dy[residual_context(dvy)], t.y - py);
  t.y = checked<uint16_t>(c.bad, int64_t{py} + dy, 0, l.max_y);
  code_heading(c, m, &b, t);
  t.reserved = 0;
  ctx.prev_dvx = dvx;
  ctx.prev = t;
}

}  // namespace throng::protocol
