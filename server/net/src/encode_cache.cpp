#include "encode_cache.hpp"

#include <chrono>

#include "clock.hpp"

namespace throng::net::detail {

EncodedPtr EncodeCache::get(const protocol::ViewPtr& baseline, const protocol::ViewPtr& target,
                            uint64_t tick_time_us) {
  const std::pair<const void*, const void*> key{baseline.get(), target.get()};
  if (const auto it = map_.find(key); it != map_.end()) {
    AtomicCounters::add(counters_.encode_cache_hits);
    return it->second.encoded;
  }
  const auto t0 = Clock::now();
  auto encoded = std::make_shared<const protocol::EncodedSnapshot>(
      protocol::encode_snapshot(quant_, baseline.get(), *target, tick_time_us));
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
  AtomicCounters::add(counters_.encodes);
  AtomicCounters::add(counters_.encode_ns, static_cast<uint64_t>(ns));
  map_.emplace(key, Entry{baseline, target, encoded});
  return encoded;
}

}  // namespace throng::net::detail
