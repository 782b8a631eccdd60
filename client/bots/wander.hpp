#pragma once
// Scripted player input: a seeded random walk of the leader. A new heading every 1-3 s, at
// half to full speed; one time in five the player stops instead.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include "throng/protocol/packet.hpp"

namespace throng::bots {

class Wander {
public:
  using Clock = std::chrono::steady_clock;

  explicit Wander(uint64_t seed) : rng_(seed) {}

  // The input to hold from `now`; `changed` tells whether it differs from the last one.
  protocol::ClientInput at(Clock::time_point now, bool& changed) {
    changed = false;
    if (now < next_) return current_;
    changed = true;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (unit(rng_) < 0.2) {
      current_ = {};
    } else {
      const double angle = 2 * std::numbers::pi * unit(rng_);
      const double speed = 0.5 + 0.5 * unit(rng_);
      current_.move_x = static_cast<int16_t>(std::lround(32767 * speed * std::cos(angle)));
      current_.move_y = static_cast<int16_t>(std::lround(32767 * speed * std::sin(angle)));
      current_.buttons = 0;
    }
    next_ = now + std::chrono::duration_cast<Clock::duration>(
                      std::chrono::duration<double>(1.0 + 2.0 * unit(rng_)));
    return current_;
  }

private:
  std::mt19937_64 rng_;
  Clock::time_point next_{};
  protocol::ClientInput current_{};
};

}  // namespace throng::bots
