#include "snapshot_receiver.hpp"

#include <algorithm>
#include <utility>

namespace throng::client::detail {

using protocol::Drop;
using protocol::kNoBaselineSeq;
using protocol::kNoTick;
using protocol::seq_newer;

SnapshotReceiver::SnapshotReceiver(const protocol::Quantization& q, bool decode,
                                   ReceiverCounters& counters)
    : q_(q), decode_(decode), c_(counters) {}

uint64_t SnapshotReceiver::missed() const {
  const uint64_t done = c_.snapshots + pending_.size();
  return c_.expected > done ? c_.expected - done : 0;
}

void SnapshotReceiver::note_seen(uint16_t seq) {
  // Every sequence number between the highest seen and this one was sent (the server numbers
  // each client's snapshots consecutively), so gaps count as expected even if nothing arrives.
  if (!any_seen_) {
    any_seen_ = true;
    highest_seen_ = seq;
    ++c_.expected;
  } else if (seq_newer(seq, highest_seen_)) {
    c_.expected += protocol::snapshot_seqs_between(seq, highest_seen_);
    highest_seen_ = seq;
  }
}

SnapshotReceiver::Pending* SnapshotReceiver::find_pending(uint16_t seq) {
  for (auto& p : pending_)
    if (p.seq == seq) return &p;
  return nullptr;
}

void SnapshotReceiver::erase_pending(uint16_t seq) {
  std::erase_if(pending_, [seq](const Pending& p) { return p.seq == seq; });
}

// Incomplete snapshots that fell kMaxAge behind the newest complete one will not be acked in
// time to serve as a baseline; their missing parts are lost.
void SnapshotReceiver::forget_old_pending() {
  if (!acks_.any()) return;
  const uint16_t newest = acks_.ack();
  std::erase_if(pending_, [newest](const Pending& p) {
    return seq_newer(newest, p.seq) && static_cast<uint16_t>(newest - p.seq) > kMaxAge;
  });
}

SnapshotReceiver::Pending* SnapshotReceiver::start_pending(const protocol::SnapshotPacketHeader& h,
                                                           const protocol::PartHeader& ph) {
  if (pending_.size() >= kMaxPending) {
    // Give up on the oldest incomplete snapshot: a newer one is more useful.
    auto oldest = pending_.begin();
    for (auto it = pending_.begin(); it != pending_.end(); ++it)
      if (seq_newer(oldest->seq, it->seq)) oldest = it;
    pending_.erase(oldest);
  }
  Pending p;
  p.seq = h.seq;
  p.baseline_seq = h.baseline_seq;
  p.first = ph;
  pending_.push_back(std::move(p));
  return &pending_.back();
}

// Finds the view this snapshot was coded against. The server's baseline only moves forward, so
// a newer baseline retires every older view.
bool SnapshotReceiver::resolve_baseline(Pending& p) {
  if (p.baseline_seq == kNoBaselineSeq) return true;
  for (const auto& v : views_) {
    if (v.seq == p.baseline_seq && v.view->tick == p.first.baseline_tick) {
      p.baseline = v.view;
      break;
    }
  }
  if (!p.baseline) return false;
  if (!any_baseline_ || seq_newer(p.baseline_seq, newest_baseline_)) {
    any_baseline_ = true;
    newest_baseline_ = p.baseline_seq;
    std::erase_if(views_, [b = p.baseline_seq](const Stored& v) { return seq_newer(b, v.seq); });
  }
  return true;
}

void SnapshotReceiver::store(uint16_t seq, protocol::ViewPtr view) {
  if (views_.size() >= kMaxViews) views_.erase(views_.begin());
  views_.push_back({seq, view});
  if (!latest_ || seq_newer(seq, latest_seq_)) {
    latest_ = std::move(view);
    latest_seq_ = seq;
  }
}

bool SnapshotReceiver::verify(const protocol::View& view) const {
  if (view.agents.size() > kMaxSaneAgents) return false;
  const float max_x = q_.max_x + protocol::kPositionQuantum;
  const float max_y = q_.max_y + protocol::kPositionQuantum;
  for (size_t i = 0; i < view.agents.size(); ++i) {
    const auto& a = view.agents[i];
    if (i > 0 && !(view.agents[i - 1].id < a.id)) return false;
    if (a.id == protocol::kNoAgent || a.heading >= protocol::kHeadingSteps) return false;
    if (a.kind > static_cast<uint8_t>(protocol::WireKind::Remote)) return false;
    if (q_.x_of(a) > max_x || q_.y_of(a) > max_y) return false;
  }
  return true;
}

std::optional<Completed> SnapshotReceiver::complete(Pending& p) {
  Completed done;
  done.seq = p.seq;
  done.tick = p.first.tick;
  done.tick_time_us = p.first.tick_time_us;
  const uint64_t bytes = p.bytes;
  const bool full = p.baseline_seq == kNoBaselineSeq;
  if (decode_) {
    auto view = protocol::assemble(std::move(p.parts));
    if (!view) {
      c_.drop(view.error());
      ++c_.decode_errors;
      erase_pending(done.seq);
      return std::nullopt;
    }
    if (view->tick != done.tick || !verify(*view)) ++c_.verify_failures;
    c_.snapshot_agents += view->agents.size();
    done.view = std::make_shared<const protocol::View>(std::move(*view));
    store(done.seq, done.view);
  }
  erase_pending(done.seq);
  acks_.received(done.seq);
  ++c_.snapshots;
  c_.snapshot_bytes += bytes;
  if (full) ++c_.full_snapshots;
  forget_old_pending();
  return done;
}

std::optional<Completed> SnapshotReceiver::on_part(const protocol::SnapshotPacketHeader& h,
                                                   std::span<const uint8_t> part,
                                                   size_t datagram_bytes, const PartSink& sink) {
  const auto ph = protocol::parse_part_header(part);
  if (!ph) {
    c_.drop(ph.error());
    return std::nullopt;
  }
  // The packet header and the part header must tell the same story about the baseline.
  if ((h.baseline_seq == kNoBaselineSeq) != (ph->baseline_tick == kNoTick)) {
    c_.drop(Drop::BadValue);
    return std::nullopt;
  }
  if (acks_.any()) {
    if (protocol::acked_by(h.seq, acks_.ack(), acks_.bits())) {
      ++c_.duplicates;
      return std::nullopt;
    }
    if (seq_newer(acks_.ack(), h.seq) && static_cast<uint16_t>(acks_.ack() - h.seq) > kMaxAge) {
      ++c_.late_parts;
      return std::nullopt;
    }
  }

  Pending* p = find_pending(h.seq);
  if (p == nullptr) {
    p = start_pending(h, *ph);
    if (decode_ && !resolve_baseline(*p)) {
      // Reordering can bring a part coded against a view already retired by a newer baseline;
      // that is late, not broken. A baseline we should still hold and do not is an error.
      const bool retired = any_baseline_ && seq_newer(newest_baseline_, h.baseline_seq);
      if (retired) {
        ++c_.late_parts;
      } else {
        c_.drop(Drop::NoBaseline);
        ++c_.decode_errors;
      }
      erase_pending(h.seq);
      note_seen(h.seq);
      return std::nullopt;
    }
  } else {
    const auto& f = p->first;
    if (p->baseline_seq != h.baseline_seq || f.tick != ph->tick ||
        f.baseline_tick != ph->baseline_tick || f.count != ph->count ||
        f.tick_time_us != ph->tick_time_us) {
      c_.drop(Drop::BadValue);
      return std::nullopt;
    }
  }
  note_seen(h.seq);
  if (p->have.test(ph->index)) {
    ++c_.duplicates;
    return std::nullopt;
  }

  if (decode_) {
    auto decoded = protocol::decode_part(q_, p->baseline.get(), part);
    if (!decoded) {
      c_.drop(decoded.error());
      ++c_.decode_errors;
      return std::nullopt;
    }
    c_.decoded_agents += decoded->agents.size();
    if (sink) {
      // Gone from this part's id range: known before (in the baseline, or in the newest view
      // if newer) and absent now.
      removed_.clear();
      const auto& agents = decoded->agents;
      const uint32_t lo = ph->id_lo, hi = ph->id_hi;
      const protocol::View* base = p->baseline.get();
      const protocol::View* newest = latest_.get() != base ? latest_.get() : nullptr;
      for (const protocol::View* ref : {base, newest}) {
        if (ref == nullptr) continue;
        auto it =
            std::lower_bound(ref->agents.begin(), ref->agents.end(), lo,
                             [](const protocol::AgentState& a, uint32_t id) { return a.id < id; });
        size_t j = 0;
        for (; it != ref->agents.end() && it->id <= hi; ++it) {
          while (j < agents.size() && agents[j].id < it->id) ++j;
          if (j == agents.size() || agents[j].id != it->id) removed_.push_back(it->id);
        }
      }
      std::sort(removed_.begin(), removed_.end());
      removed_.erase(std::unique(removed_.begin(), removed_.end()), removed_.end());
      sink(ph->tick, agents, removed_);
    }
    p->parts.push_back(std::move(*decoded));
  }
  p->have.set(ph->index);
  ++p->received;
  p->bytes += datagram_bytes;
  ++c_.parts;
  if (p->received == ph->count) return complete(*p);
  return std::nullopt;
}

}  // namespace throng::client::detail
