#pragma once
// Tick times from the simulation thread (Server::record_tick), summarised per stats interval
// for ServerStats: p50 and p99 over the interval's ticks, totals over the run.

#include <cstdint>
#include <mutex>
#include <vector>

namespace throng::net::detail {

struct TickSummary {
  uint64_t ticks = 0, late_ticks = 0;  // whole run
  float p50_ms = 0, p99_ms = 0;        // this interval; 0 when it had no ticks
};

class TickStats {
public:
  void record(double tick_ms, bool late);  // any thread
  TickSummary take_interval();             // starts a new interval

private:
  std::mutex mutex_;
  std::vector<float> interval_;
  std::vector<float> scratch_;
  uint64_t ticks_ = 0, late_ = 0;
};

// Nearest-rank percentile (q in [0, 1]) of `values`, reordering them; 0 for none.
float percentile(std::vector<float>& values, double q);

}  // namespace throng::net::detail
