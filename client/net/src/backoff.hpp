#pragma once
// Reconnect delays: exponential backoff with "equal jitter" (M. Brooker, "Exponential Backoff
// And Jitter", AWS Architecture Blog, 2015): half the exponential delay is fixed, half random,
// so a server restart does not see every client come back in the same instant, yet no client
// waits much less than the exponential schedule says.

#include <algorithm>
#include <cmath>

namespace throng::client::detail {

// `attempt`: failures since the last success (0 for the first retry). `unit_random` in [0, 1).
inline double backoff_delay_s(double min_s, double max_s, unsigned attempt, double unit_random) {
  min_s = std::max(0.0, min_s);
  max_s = std::max(min_s, max_s);
  // 2^attempt overflows nothing here: the exponent is capped well before double's range ends.
  const double exp_delay = std::min(max_s, min_s * std::exp2(std::min(attempt, 60u)));
  const double u = std::clamp(unit_random, 0.0, 1.0);
  return exp_delay / 2 + u * exp_delay / 2;
}

}  // namespace throng::client::detail
