#pragma once
// Interest management for one client: which agents its next snapshot carries fresh, when its
// viewport or its bandwidth budget says it cannot have them all.
//
// Priority accumulator (Fiedler, "State Synchronization", 2015; the same idea as Quake III's
// per-entity priorities): every snapshot, each agent's accumulator grows by its priority:
//   the client's own leader and its team   10
//   inside the viewport (plus a margin)    1
//   outside the viewport                   0.05  (about every 20 snapshots)
//   no viewport (budget short)             1
// Agents whose accumulator reached 1 are candidates; the highest ones, as many as the bit
// budget pays for, are sent fresh and their accumulators reset. Agents not picked keep the
// state the client already holds (the baseline's: coded as 'held'), or are absent if the
// client holds none.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::net::detail {

inline constexpr float kViewportMargin = 2.0f;  // m: agents about to walk into view
inline constexpr float kPriorityOwn = 10.0f;
inline constexpr float kPriorityInside = 1.0f;
inline constexpr float kPriorityOutside = 0.05f;

struct InterestRequest {
  const protocol::View* frame = nullptr;     // everything, this tick
  const protocol::View* baseline = nullptr;  // what the client holds; null: nothing
  std::optional<protocol::Viewport> viewport;
  uint32_t leader = protocol::kNoAgent;  // the client's own leader (players)
  size_t max_fresh = 0;                  // agents the budget pays for
};

struct InterestResult {
  std::shared_ptr<protocol::View> view;
  size_t fresh = 0, held = 0;
};

class Interest {
public:
  InterestResult build(const protocol::Quantization& q, const InterestRequest& request);

private:
  std::vector<std::pair<uint32_t, float>> acc_;  // by id, sorted: the accumulators
  std::vector<std::pair<uint32_t, float>> next_;
  std::vector<uint32_t> candidates_;  // indices into the frame
  std::vector<uint8_t> fresh_;
};

}  // namespace throng::net::detail
