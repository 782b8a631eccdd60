#pragma once
// What the snapshot encoder and decoder share (SPEC.md §5): the part header, the wire limits a
// Quantization implies, and the adaptive models of one part. Every part starts from fresh
// models, so it decodes on its own.

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

#include "throng/protocol/snapshot.hpp"
#include "value_coder.hpp"

namespace throng::protocol {

inline constexpr size_t kPartHeaderBytes = 26;
// Items (adds and baseline agents) per part. Bounds the decoder's work and memory for a part
// whose body claims more agents than it could plausibly hold.
inline constexpr size_t kMaxItemsPerPart = 65535;
inline constexpr uint8_t kKnownFlags = kFlagLeader | kFlagPlayer | kFlagHeadingFree | kFlagGhost;
inline constexpr uint8_t kMaxWireKind = static_cast<uint8_t>(WireKind::Remote);

// Largest quantized coordinate for an axis from lo to hi (m): its extent in cm, rounded.
inline uint16_t extent_cm(float lo, float hi) {
  const double v = (static_cast<double>(hi) - lo) * 100.0;
  if (!(v > 0)) return 0;
  const double r = std::round(v);
  return r >= 65535 ? uint16_t{65535} : static_cast<uint16_t>(r);
}

struct WireLimits {
  uint16_t max_x = 0, max_y = 0;  // largest valid x, y
  int x_bits = 0, y_bits = 0;     // direct bits for an absolute coordinate
  explicit WireLimits(const Quantization& q)
      : max_x(extent_cm(q.min_x, q.max_x)),
        max_y(extent_cm(q.min_y, q.max_y)),
        x_bits(std::bit_width(max_x)),
        y_bits(std::bit_width(max_y)) {}
};

// The state as the wire can carry it: coordinates inside the bounds, headings in range, known
// kinds and flags, reserved zero. The encoder codes legal(target) against legal(baseline), so
// the receiver's copy of the baseline (which it decoded, so it is legal) matches exactly.
inline AgentState legal(AgentState a, const WireLimits& l) {
  a.x = std::min(a.x, l.max_x);
  a.y = std::min(a.y, l.max_y);
  a.heading &= kHeadingSteps - 1;
  if (a.kind > kMaxWireKind) a.kind = 0;
  a.flags &= kKnownFlags;
  a.reserved = 0;
  return a;
}

inline constexpr size_t kFractionBuckets = 3;
inline constexpr size_t kResidualContexts = 1 + kFractionBuckets;

struct PartModels {
  // Item structure.
  std::array<rc::Prob, 2> add_follows;  // by: the previous item was an add
  rc::Prob removed;
  std::array<rc::Prob, 2> held;  // by: the previous kept agent was held
  ValueModel gap;                // ids skipped before an add
  // Attributes.
  rc::Prob same_attrs;     // add: kind, team, flags as the previous agent
  rc::Prob attrs_changed;  // kept: kind, team or flags changed
  ValueModel kind, team, flags;
  // Kept agents: position residuals against the prediction (contexts: snapshot_agent.hpp).
  std::array<ValueModel, kResidualContexts> dx, dy;
  ValueModel dheading;
  std::array<rc::Prob, 2> derived;  // heading is heading_of(v); by: add, kept
  // Adds: absolute velocity.
  ValueModel vx, vy;
};

// Running state of a part, besides the models: what the contexts look at.
struct PartContext {
  bool prev_add = false;
  bool prev_held = false;
  AgentState prev;  // the previous agent coded (target state), for same_attrs
};

}  // namespace throng::protocol
