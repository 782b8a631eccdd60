#pragma once
// One frame's snapshot encodings, keyed by (baseline view, target view). Encoding is a pure
// function of those two views (snapshot.hpp), so every client that acknowledged the same
// baseline and gets the shared target is sent the same bytes: the encoding cost grows with
// the number of distinct baselines in flight, not with the number of clients. Views are
// immutable and kept alive by the clients' rings and the frame, so their addresses are
// stable keys for the frame's lifetime; the cache is cleared with every frame.

#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <utility>

#include "atomic_counters.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::net::detail {

using EncodedPtr = std::shared_ptr<const protocol::EncodedSnapshot>;

class EncodeCache {
public:
  EncodeCache(const protocol::Quantization& q, AtomicCounters& counters)
      : quant_(q), counters_(counters) {}

  void clear() { map_.clear(); }
  // The encoding of target against baseline (null: full), made now or found. The key is the
  // pair of addresses, so the entry holds both views: a view freed mid-frame (a client's own
  // view, a ring entry) could otherwise be reallocated at the same address for another client
  // and hit its encoding.
  EncodedPtr get(const protocol::ViewPtr& baseline, const protocol::ViewPtr& target,
                 uint64_t tick_time_us);
  [[nodiscard]] size_t size() const { return map_.size(); }

private:
  struct KeyHash {
    size_t operator()(const std::pair<const void*, const void*>& k) const {
      const auto a = std::hash<const void*>{}(k.first);
      const auto b = std::hash<const void*>{}(k.second);
      return a ^ (b + 0x9e3779b97f4a7c15ull + (a << 6) + (a >> 2));  // boost::hash_combine
    }
  };
  protocol::Quantization quant_;
  AtomicCounters& counters_;
  struct Entry {
    protocol::ViewPtr baseline, target;  // keep the key's addresses taken
    EncodedPtr encoded;
  };
  std::unordered_map<std::pair<const void*, const void*>, Entry, KeyHash> map_;
};

}  // namespace throng::net::detail
