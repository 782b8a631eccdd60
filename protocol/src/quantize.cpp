// Quantization to the wire (SPEC.md §5.1), the integer heading of a velocity (§5.3), the
// position prediction and the derived velocity (§5.4, motion.hpp). Everything the decoder
// recomputes is integer-only, so encoder and decoder agree bit for bit on every platform and
// compiler.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "motion.hpp"
#include "snapshot_model.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::protocol {

namespace {

// kTanSteps[k] = round(tan((k + 0.5) · 2π / 1024) · 2^16), k = 0 … 127: the boundaries between
// heading steps inside the first octant (generated once with Python's math.tan, then frozen).
constexpr std::array<uint32_t, 128> kTanSteps = {
    201,   603,   1005,  1408,  1810,  2213,  2615,  3018,  3421,  3825,  4228,  4632,  5036,
    5441,  5846,  6252,  6658,  7064,  7471,  7879,  8287,  8696,  9106,  9516,  9927,  10339,
    10751, 11165, 11579, 11994, 12410, 12827, 13245, 13664, 14084, 14506, 14928, 15352, 15776,
    16202, 16630, 17058, 17489, 17920, 18353, 18787, 19223, 19661, 20100, 20541, 20983, 21427,
    21873, 22321, 22771, 23223, 23676, 24132, 24590, 25049, 25511, 25975, 26442, 26911, 27382,
    27855, 28331, 28810, 29291, 29775, 30261, 30751, 31243, 31738, 32236, 32736, 33240, 33748,
    34258, 34772, 35289, 35809, 36333, 36861, 37392, 37927, 38465, 39008, 39555, 40105, 40660,
    41219, 41782, 42350, 42923, 43500, 44081, 44668, 45259, 45856, 46457, 47064, 47676, 48294,
    48917, 49546, 50181, 50822, 51469, 52122, 52782, 53448, 54121, 54801, 55488, 56182, 56883,
    57592, 58309, 59033, 59766, 60506, 61255, 62013, 62780, 63556, 64341, 65135,
};
static_assert(kHeadingSteps == 1024, "the table is for 10-bit headings");

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kCmPerM = 100.0;  // 1 / kPositionQuantum, exact in double

// kBucketSteps[j] = the number of entries of kTanSteps ≤ 256 · j, j = 0 … 256: where the
// search for t starts. Consecutive entries are more than 256 apart, so at most one more entry
// lies in (256 · j, t] for t < 256 · (j + 1).
constexpr std::array<uint8_t, 257> kBucketSteps = [] {
  std::array<uint8_t, 257> b{};
  for (size_t j = 0; j < b.size(); ++j) {
    uint8_t n = 0;
    while (n < kTanSteps.size() && kTanSteps[n] <= 256 * j) ++n;
    b[j] = n;
  }
  return b;
}();
static_assert([] {
  for (size_t k = 1; k < kTanSteps.size(); ++k) {
    if (kTanSteps[k] - kTanSteps[k - 1] <= 256) return false;
  }
  return true;
}());

// Steps (0 … 128) of atan(num / den) for 0 ≤ num ≤ den, den > 0: how many boundaries the
// ratio has passed, so the result rounds to the nearest step (within one at a boundary).
// num ≤ 2^15, so num · 2^16 fits 32 bits.
uint32_t octant_steps(uint32_t num, uint32_t den) {
  const uint32_t t = (num << 16) / den;  // ≤ 65536
  uint32_t s = kBucketSteps[t >> 8];
  if (s < kTanSteps.size() && kTanSteps[s] <= t) ++s;
  return s;
}

uint16_t clamp_cm(double v, uint16_t max) {
  if (!(v > 0)) return 0;  // also NaN
  const double r = std::round(v);
  return r >= max ? max : static_cast<uint16_t>(r);
}

int16_t quantize_velocity(float v) {
  if (!std::isfinite(v)) return 0;
  const double q = std::round(static_cast<double>(v) * kVelocityStepsPerMps);
  return static_cast<int16_t>(std::clamp(q, -32767.0, 32767.0));
}

}  // namespace

uint16_t heading_of(int16_t vx, int16_t vy) {
  const auto ax = static_cast<uint32_t>(std::abs(int32_t{vx}));
  const auto ay = static_cast<uint32_t>(std::abs(int32_t{vy}));
  if (ax == 0 && ay == 0) return 0;
  // Angle in the first quadrant, in steps (a quarter turn is 256), by octant symmetry.
  const uint32_t a = ay <= ax ? octant_steps(ay, ax) : 256 - octant_steps(ax, ay);
  uint32_t h = 0;
  if (vx >= 0 && vy >= 0) {
    h = a;
  } else if (vx < 0 && vy >= 0) {
    h = 512 - a;
  } else if (vx < 0) {
    h = 512 + a;
  } else {
    h = 1024 - a;
  }
  return static_cast<uint16_t>(h & (kHeadingSteps - 1));
}

uint16_t predict_position(uint16_t p, int16_t v, uint32_t ticks, uint16_t tick_rate) {
  return Motion(ticks, tick_rate).predict(p, v).p;
}

int16_t derive_velocity(int16_t v_base, int32_t displacement_cm, uint32_t ticks,
                        uint16_t tick_rate) {
  return Motion(ticks, tick_rate).derive(v_base, displacement_cm);
}

AgentState Quantization::quantize(uint32_t id, float x, float y, float vx, float vy,
                                  float heading_rad, WireKind kind, uint8_t team, uint8_t flags,
                                  uint16_t fallback_heading) const {
  AgentState a;
  a.id = id;
  a.x = clamp_cm((static_cast<double>(x) - min_x) * kCmPerM, extent_cm(min_x, max_x));
  a.y = clamp_cm((static_cast<double>(y) - min_y) * kCmPerM, extent_cm(min_y, max_y));
  a.vx = quantize_velocity(vx);
  a.vy = quantize_velocity(vy);
  if (std::isfinite(heading_rad)) {
    const double turns = static_cast<double>(heading_rad) / kTwoPi;
    const double steps = std::round((turns - std::floor(turns)) * kHeadingSteps);
    a.heading = static_cast<uint16_t>(static_cast<uint32_t>(steps) & (kHeadingSteps - 1));
  } else if (a.vx != 0 || a.vy != 0) {
    a.heading = heading_of(a.vx, a.vy);
  } else {
    a.heading = fallback_heading & (kHeadingSteps - 1);
  }
  a.kind = static_cast<uint8_t>(kind);
  a.team = team;
  a.flags = flags;
  return a;
}

float Quantization::x_of(const AgentState& a) const {
  return static_cast<float>(min_x + static_cast<double>(a.x) / kCmPerM);
}

float Quantization::y_of(const AgentState& a) const {
  return static_cast<float>(min_y + static_cast<double>(a.y) / kCmPerM);
}

float Quantization::vx_of(const AgentState& a) {
  return static_cast<float>(a.vx) / kVelocityStepsPerMps;
}

float Quantization::vy_of(const AgentState& a) {
  return static_cast<float>(a.vy) / kVelocityStepsPerMps;
}

float Quantization::heading_rad_of(const AgentState& a) {
  return static_cast<float>(kTwoPi * (a.heading & (kHeadingSteps - 1)) / kHeadingSteps);
}

bool Quantization::valid() const {
  const bool finite =
      std::isfinite(min_x) && std::isfinite(min_y) && std::isfinite(max_x) && std::isfinite(max_y);
  if (!finite || !(min_x < max_x) || !(min_y < max_y) || tick_rate == 0) return false;
  // 655.35 m plus half a quantum of float slack: the extent must round to ≤ 65535 cm.
  const double ex = (static_cast<double>(max_x) - min_x) * kCmPerM;
  const double ey = (static_cast<double>(max_y) - min_y) * kCmPerM;
  return ex < 65535.5 && ey < 65535.5;
}

}  // namespace throng::protocol
