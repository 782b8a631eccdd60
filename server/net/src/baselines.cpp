// Which acknowledged snapshot each client's next snapshot is coded against.
//
// Each client may use any snapshot it acknowledged from its last baseline on (it keeps
// those; SPEC.md §6.2). The newest is the cheapest delta, but clients whose acks arrived a
// frame apart would then sit on different baselines and cost one encode each. So the server
// counts, per frame, how many clients could use each shared snapshot (by view: a baseline is
// the view the decoder reconstructed, EncodedSnapshot::view, which clients that got the same
// encoding share), and each client takes the most popular of its candidates, the newest on a
// tie. Candidates are at most kBaselineSlack frames older than
// the client's newest acked one (frames as they come: when the network thread is behind and
// frames are coalesced, a frame spans more ticks), which bounds what this costs in delta size.

#include <algorithm>

#include "server_impl.hpp"

namespace throng::net {

namespace {
constexpr uint32_t kBaselineSlack = 2;

uint32_t count_of(const std::vector<std::pair<const void*, uint32_t>>& popularity,
                  const void* view) {
  const auto it = std::find_if(popularity.begin(), popularity.end(),
                               [&](const auto& p) { return p.first == view; });
  return it == popularity.end() ? 0 : it->second;
}
}  // namespace

void Server::Impl::count_baselines() {
  popularity.clear();
  const uint32_t slack = kBaselineSlack * std::max(ticks_per_snapshot, frame_ticks);
  for (const auto& [id, s] : sessions) {
    if (s->state != detail::UdpState::Streaming || s->viewport) continue;
    const detail::SentSnapshot* newest = s->newest_acked();
    if (!newest || !newest->shared) continue;
    for (const auto& e : s->ring) {
      if (!e.acked || !e.shared || newest->tick - e.tick > slack) continue;
      const void* key = e.view.get();
      const auto it = std::find_if(popularity.begin(), popularity.end(),
                                   [&](const auto& p) { return p.first == key; });
      if (it == popularity.end()) {
        popularity.emplace_back(key, 1);
      } else {
        ++it->second;
      }
    }
  }
}

const detail::SentSnapshot* Server::Impl::choose_baseline(const detail::Session& s) const {
  const detail::SentSnapshot* newest = s.newest_acked();
  if (!newest || !newest->shared || s.viewport) return newest;
  const uint32_t slack = kBaselineSlack * std::max(ticks_per_snapshot, frame_ticks);
  const detail::SentSnapshot* best = newest;
  uint32_t best_count = 0;
  for (const auto& e : s.ring) {  // oldest first: a later equal count wins (newer)
    if (!e.acked || !e.shared || newest->tick - e.tick > slack) continue;
    const uint32_t count = count_of(popularity, e.view.get());
    if (count >= best_count) {
      best = &e;
      best_count = count;
    }
  }
  return best;
}

}  // namespace throng::net
