#include "tick_stats.hpp"

#include <algorithm>
#include <cmath>

namespace throng::net::detail {

namespace {
// A stalled reader must not let the buffer grow without bound: at 60 Hz and a 1 s interval
// this holds over a minute of ticks; past it the interval keeps its first samples.
constexpr size_t kMaxSamples = 4096;
}  // namespace

void TickStats::record(double tick_ms, bool late) {
  const std::lock_guard lock(mutex_);
  ++ticks_;
  if (late) ++late_;
  if (interval_.size() < kMaxSamples) interval_.push_back(static_cast<float>(tick_ms));
}

TickSummary TickStats::take_interval() {
  TickSummary s;
  {
    const std::lock_guard lock(mutex_);
    scratch_.swap(interval_);
    interval_.clear();
    s.ticks = ticks_;
    s.late_ticks = late_;
  }
  s.p50_ms = percentile(scratch_, 0.50);
  s.p99_ms = percentile(scratch_, 0.99);
  return s;
}

float percentile(std::vector<float>& values, double q) {
  if (values.empty()) return 0.0f;
  // Nearest rank: the ceil(q * n)-th smallest value (1-based).
  const auto n = static_cast<double>(values.size());
  size_t rank = static_cast<size_t>(std::ceil(std::clamp(q, 0.0, 1.0) * n));
  rank = std::clamp<size_t>(rank, 1, values.size());
  std::nth_element(values.begin(), values.begin() + static_cast<long>(rank - 1), values.end());
  return values[rank - 1];
}

}  // namespace throng::net::detail
