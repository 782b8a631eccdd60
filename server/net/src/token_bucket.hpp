#pragma once
// Per-client bandwidth budget: a token bucket (Turner 1986; RFC 2697's single-rate form) in
// bits. It refills at the budget rate up to `capacity` and may go into debt by one send, so
// a snapshot slightly over what is left is still sent whole and paid for afterwards.

#include <algorithm>

#include "clock.hpp"

namespace throng::net::detail {

// A client's bucket holds this many seconds of its budget: a first full snapshot of 10,000
// agents (about 85 kB) fits in 2 Mbit/s × 0.5 s without waiting.
inline constexpr double kBucketSeconds = 0.5;

class TokenBucket {
public:
  TokenBucket() = default;
  TokenBucket(double rate_bps, double capacity_bits, Clock::time_point now)
      : rate_(rate_bps), capacity_(capacity_bits), tokens_(capacity_bits), last_(now) {}

  void refill(Clock::time_point now) {
    const double dt = std::max(0.0, seconds_between(last_, now));
    tokens_ = std::min(capacity_, tokens_ + dt * rate_);
    last_ = now;
  }
  [[nodiscard]] double tokens() const { return tokens_; }
  void spend(double bits) { tokens_ -= bits; }

private:
  double rate_ = 0, capacity_ = 0, tokens_ = 0;
  Clock::time_point last_{};
};

}  // namespace throng::net::detail
