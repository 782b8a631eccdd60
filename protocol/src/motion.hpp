#pragma once
// The integer kinematics encoder and decoder share (SPEC.md §5.4): the position a velocity
// predicts over a number of ticks, and the velocity derived from a displacement. One snapshot
// has one tick interval, so the divisors are fixed per snapshot and each division becomes a
// multiplication (Motion is built once per part; predict_position and derive_velocity build one
// per call, so the public functions and the codec cannot disagree).

#include <algorithm>
#include <cstdint>

#include "throng/protocol/snapshot.hpp"

namespace throng::protocol {

// Exact floor(x / d) for x < 2^63 and a fixed d ≥ 1, by a multiplication with m =
// floor((2^64 − 1) / d) and one correction (Granlund & Montgomery, "Division by invariant
// integers using multiplication", PLDI 1994, §4): m ≥ 2^64/d − 1, so x·m / 2^64 > x/d − 1 and
// the estimate is the quotient or one less.
class Divider {
public:
  explicit Divider(uint64_t d) : d_(d < 1 ? 1 : d), m_(~uint64_t{0} / d_) {}
  [[nodiscard]] uint64_t operator()(uint64_t x) const {
    __extension__ using u128 = unsigned __int128;
    uint64_t q = static_cast<uint64_t>((static_cast<u128>(x) * m_) >> 64);
    if (x - q * d_ >= d_) ++q;
    return q;
  }

private:
  uint64_t d_, m_;
};

// a / b rounded half away from zero, b > 0, |a| < 2^62; `by_2b` divides by 2·b.
inline int64_t round_div(int64_t a, int64_t b, const Divider& by_2b) {
  const auto mag = static_cast<int64_t>(by_2b(static_cast<uint64_t>(2 * (a < 0 ? -a : a) + b)));
  return a < 0 ? -mag : mag;
}

struct Prediction {
  uint16_t p = 0;
  int64_t remainder = 0;  // exact prediction − p, in 1/tick_rate cm; |remainder| ≤ rate / 2
};

class Motion {
public:
  Motion(uint32_t ticks, uint16_t tick_rate)
      : ticks_(ticks),
        rate_(tick_rate),
        gain_a_(square(int64_t{std::min<uint32_t>(ticks, kGainTicks)} * kVelocityFilterHz)),
        gain_r_(square(tick_rate)),
        by_two_rate_(2 * uint64_t{tick_rate}),
        by_four_ticks_(4 * uint64_t{ticks}),
        by_two_gain_den_(2 * static_cast<uint64_t>(gain_a_ + gain_r_)) {}

  // predict_position (SPEC.md §5.4): the displacement n / rate cm, n = 2 · v · ticks, rounded
  // half away from zero; the result clamped to 0 … 65535.
  [[nodiscard]] Prediction predict(uint16_t p, int16_t v) const {
    Prediction out;
    if (rate_ == 0) {
      out.p = p;
      return out;
    }
    const int64_t n = 2 * int64_t{v} * ticks_;
    const int64_t q = round_div(n, rate_, by_two_rate_);
    out.p = static_cast<uint16_t>(std::clamp<int64_t>(p + q, 0, 65535));
    out.remainder = n - q * rate_;
    return out;
  }

  // derive_velocity (snapshot.hpp, SPEC.md §5.4).
  [[nodiscard]] int16_t derive(int16_t v_base, int32_t displacement_cm) const {
    if (ticks_ == 0 || rate_ == 0) return v_base;
    // The measured velocity: d cm over ticks / rate s is d · rate / (2 · ticks) steps of
    // 2 cm/s, rounded (exact at 60 Hz and 2 ticks: 15 · d). |d| ≤ 65535, so |m| < 2^31.
    const int64_t d = std::clamp<int64_t>(displacement_cm, -65535, 65535);
    const int64_t m = round_div(d * rate_, 2 * ticks_, by_four_ticks_);
    // The filter moves v_base by the gain a = A / (A + R) of the difference; (m − v_base) · A
    // < 2^31.1 · 2^30.
    return static_cast<int16_t>(std::clamp<int64_t>(
        v_base + round_div((m - v_base) * gain_a_, gain_a_ + gain_r_, by_two_gain_den_), INT16_MIN,
        INT16_MAX));
  }

  [[nodiscard]] int64_t rate() const { return rate_; }

private:
  // The filter gain a = (Δt/τ)² / (1 + (Δt/τ)²), Δt = ticks / rate, τ = 1/kVelocityFilterHz s:
  // A = (ticks · hz)², R = rate². Why this shape: the measured velocity's error (1 cm
  // quantization over Δt) falls as 1/Δt while the true velocity wanders more the longer Δt is,
  // so the steady-state Kalman gain of a random-walk velocity (Kalata, "The tracking index",
  // IEEE Trans. AES 20(2), 1984) rises steeply with Δt: 1/2, 0.83, 0.97 for Δt = τ, 2τ, 4τ, which
  // this rational form approximates (1/2, 4/5, 16/17) in integers. τ = 1/30 s makes a = 1/2 at
  // the 30 Hz snapshot rate, the measured optimum (protocol/SPEC.md §5.4). Ticks past
  // kGainTicks count as kGainTicks (a > 1 − 10^-5 at 60 Hz already), which keeps A < 2^30.
  static constexpr uint32_t kGainTicks = 1024;
  static constexpr int64_t square(int64_t v) { return v * v; }

  int64_t ticks_, rate_;
  int64_t gain_a_, gain_r_;
  Divider by_two_rate_, by_four_ticks_, by_two_gain_den_;
};

}  // namespace throng::protocol
