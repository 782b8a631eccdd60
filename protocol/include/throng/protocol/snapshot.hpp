#pragma once
// Snapshot codec: the quantized world a client sees, coded as a delta against a baseline the
// client acknowledged (Fiedler, "Snapshot Compression"; Quake III). See protocol/SPEC.md §5.
//
// A View is the state of every agent one client knows at one tick, sorted by wire id. The
// encoder turns (baseline View, target View) into parts of at most max_part_bytes, each
// decodable on its own given the baseline; the decoder turns (baseline, part) into the target's
// agents in the part's id range. Encoding is a pure function of its inputs, so a server can
// cache one encoding per (baseline, target) and send the same bytes to every client that
// acknowledged that baseline.

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "throng/protocol/expected.hpp"

namespace throng::protocol {

inline constexpr uint32_t kNoAgent = std::numeric_limits<uint32_t>::max();
inline constexpr uint32_t kNoTick = std::numeric_limits<uint32_t>::max();

// Fixed quanta (SPEC.md §5.1). Positions: 1 cm from the scene's minimum corner. Velocities:
// 1/kVelocitySteps m/s. Headings: kHeadingBits bits over a full turn, counter-clockwise from +x.
inline constexpr float kPositionQuantum = 0.01f;  // m
inline constexpr int kVelocityStepsPerMps = 50;   // 2 cm/s
inline constexpr int kHeadingBits = 10;
inline constexpr uint16_t kHeadingSteps = 1u << kHeadingBits;

enum class WireKind : uint8_t { Virtual = 0, Tracked = 1, Remote = 2 };

// Agent flags (bit values).
inline constexpr uint8_t kFlagLeader = 1u << 0;       // leads a group
inline constexpr uint8_t kFlagPlayer = 1u << 1;       // steered by a connected player
inline constexpr uint8_t kFlagHeadingFree = 1u << 2;  // heading is its own, not the velocity's
// A tracked person the cameras lost for now; the simulation carries it on.
inline constexpr uint8_t kFlagGhost = 1u << 3;

// One agent, quantized. 20 bytes (18 used, padded to 4-byte alignment), so a 10k-agent View
// is 200 kB.
struct AgentState {
  uint32_t id = kNoAgent;  // wire id; unique among live agents, never reused within 2^32 spawns
  uint16_t x = 0, y = 0;   // cm from bounds minimum
  int16_t vx = 0, vy = 0;  // 1/kVelocityStepsPerMps m/s
  uint16_t heading = 0;    // 0 .. kHeadingSteps-1
  uint8_t kind = 0;        // WireKind
  uint8_t team = 0;        // 0: none
  uint8_t flags = 0;
  uint8_t reserved = 0;
  friend bool operator==(const AgentState&, const AgentState&) = default;
};
static_assert(sizeof(AgentState) == 20);

struct View {
  uint32_t tick = 0;
  std::vector<AgentState> agents;  // strictly increasing id
};
using ViewPtr = std::shared_ptr<const View>;

// Scene bounds and tick rate fix the mapping from metres and ticks to the wire.
struct Quantization {
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;  // m; extent at most 655.35 m
  uint16_t tick_rate = 60;                           // simulation ticks per second

  // Float → wire. Positions clamp to the bounds; velocities clamp to ±655 m/s. When the agent
  // has no heading of its own (heading_rad NaN), the heading is heading_of(vx, vy), or
  // fallback_heading when the quantized velocity is zero.
  [[nodiscard]] AgentState quantize(uint32_t id, float x, float y, float vx, float vy,
                                    float heading_rad, WireKind kind, uint8_t team, uint8_t flags,
                                    uint16_t fallback_heading = 0) const;
  [[nodiscard]] float x_of(const AgentState& a) const;  // m
  [[nodiscard]] float y_of(const AgentState& a) const;
  [[nodiscard]] static float vx_of(const AgentState& a);  // m/s
  [[nodiscard]] static float vy_of(const AgentState& a);
  [[nodiscard]] static float heading_rad_of(const AgentState& a);
  [[nodiscard]] bool valid() const;  // finite, min < max, extent ≤ 655.35 m, tick_rate > 0
};

// Heading of a quantized velocity, computed in integers only (SPEC.md §5.3) so encoder and
// decoder agree bit for bit on every platform. Undefined for (0, 0): callers check.
uint16_t heading_of(int16_t vx, int16_t vy);

// Position predicted from the baseline's velocity over `ticks` ticks (SPEC.md §5.4), exact
// integer arithmetic, clamped to the 16-bit range.
uint16_t predict_position(uint16_t p, int16_t v, uint32_t ticks, uint16_t tick_rate);

// Velocity of a kept (delta-coded, not held) agent: not sent, but derived from what encoder
// and decoder both know (SPEC.md §5.4): the baseline's velocity `v_base` moved towards the
// measured one (displacement_cm over `ticks`) by the gain a = (Δt/τ)² / (1 + (Δt/τ)²), Δt =
// ticks / tick_rate, τ = 1/kVelocityFilterHz s: 1/2 for one 30 Hz snapshot at 60 Hz, 4/5 for
// two, 16/17 for four. Exact integer arithmetic; clamped to the int16 range; v_base if ticks or
// tick_rate is 0. displacement_cm beyond ±65535 counts as ±65535.
inline constexpr int kVelocityFilterHz = 30;
int16_t derive_velocity(int16_t v_base, int32_t displacement_cm, uint32_t ticks,
                        uint16_t tick_rate);

struct EncodeOptions {
  size_t max_part_bytes = 1100;  // part header included; the UDP header and tag come on top
  // A kept agent without its own heading gets the heading of its derived velocity (one bit)
  // unless it was given as moving (≥ 0.08 m/s) and that heading is more than this many steps
  // (128: 45°) off the heading it was given; then it keeps the given heading (10 more bits).
  // An encoder choice: decoders follow whatever the bits say. 0: headings exactly as given.
  uint16_t heading_tolerance = 128;
};

struct EncodedSnapshot {
  uint32_t tick = 0;
  uint32_t baseline_tick = kNoTick;         // kNoTick: full snapshot
  std::vector<std::vector<uint8_t>> parts;  // each ≤ max_part_bytes, at least one
  size_t agents = 0;                        // agents in the target
  size_t payload_bits = 0;                  // coded agent bits, part headers excluded
  // The target as decoders reconstruct it: derived velocities and headings; store this, not
  // the input target, as the client's future baseline.
  ViewPtr view;
  [[nodiscard]] size_t bytes() const;  // all parts, headers included
};

// `baseline` may be null (full snapshot). Both views must be sorted by id; the target's tick
// must not precede the baseline's. Adds (and full snapshots) carry the target's velocities as
// given; kept agents carry derived ones (derive_velocity), so the decoded target is `view`, not
// `target`: the baseline a client holds must be a decoded view (or an EncodedSnapshot::view).
// `tick_time_us` (server wall clock at the tick, µs since the Unix epoch) travels in every part
// header so receivers can measure snapshot age.
EncodedSnapshot encode_snapshot(const Quantization& q, const View* baseline, const View& target,
                                uint64_t tick_time_us, const EncodeOptions& options = {});

struct PartHeader {
  uint32_t tick = 0;
  uint32_t baseline_tick = kNoTick;
  uint64_t tick_time_us = 0;
  uint8_t index = 0, count = 1;  // index < count ≤ 255
  uint32_t id_lo = 0;            // the part covers ids in [id_lo, id_hi]
  uint32_t id_hi = 0;
};

// Reads and checks only the part header (what a client that does not decode needs to ack).
Expected<PartHeader> parse_part_header(std::span<const uint8_t> part);

struct DecodedPart {
  PartHeader header;
  std::vector<AgentState> agents;  // the target's agents with ids in [id_lo, id_hi], sorted
};

// `baseline` must be the view at header.baseline_tick (null for a full snapshot); a mismatch
// returns Drop::NoBaseline. Never throws; corrupt bodies return Drop::BadValue or Truncated.
Expected<DecodedPart> decode_part(const Quantization& q, const View* baseline,
                                  std::span<const uint8_t> part);

// Joins the decoded parts of one snapshot (all of them, any order) into the target View.
// Returns Drop::BadValue if parts are missing, duplicated, overlap or disagree on the tick.
Expected<View> assemble(std::vector<DecodedPart> parts);

}  // namespace throng::protocol
