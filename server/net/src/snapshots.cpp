// Snapshots out: on each snapshot tick, for every streaming client, pick the baseline (the
// newest snapshot it acknowledged that is still in its ring, else none: a full snapshot) and
// the target (the shared view of the whole world, or a view of its own when it sent a
// viewport or its budget is short, see interest.hpp), encode through the frame's cache, and
// queue each part as the client's header + the shared part bytes for one sendmmsg batch.
//
// "Short" means the shared view would not fit even at half the snapshot rate. A client a
// little over its budget skips snapshots instead (its bucket refills) and keeps getting the
// shared bytes: a view of its own is an encoding of its own, and a crowd slightly too big for
// everyone's budget would otherwise cost one encode per client.

#include <algorithm>
#include <cmath>

#include "server_impl.hpp"
#include "throng/protocol/version.hpp"

namespace throng::net {

using detail::Clock;

namespace {

// First guesses of coded bits per agent, until a client's own encodes say better: a delta
// of a walking agent (the codec's target is ≤ 4 bits) and an agent sent fresh (delta or full).
constexpr double kGuessBitsPerAgent = 8.0;
constexpr double kGuessBitsPerFresh = 48.0;
constexpr double kEstimateGain = 0.25;  // EWMA weight of the newest sample
// A client's own view is filled to this fraction of the bits it may spend, since the
// estimate is an average and held agents cost a little too.
constexpr double kFillFraction = 0.9;
// A client without a viewport keeps the shared view while it can afford it at this fraction
// of the snapshot rate or more (15 Hz at 30 Hz: still two snapshots per 100 ms interpolation
// delay); beyond that its budget is short and it gets a view of its own.
constexpr double kMinSharedRate = 0.5;

double ewma(double old, double sample) {
  return old <= 0 ? sample : old + kEstimateGain * (sample - old);
}

// Wire bytes of an encoding sent to one client: its header per part (and tag when sealed).
size_t wire_bytes(const protocol::EncodedSnapshot& e, bool sealed) {
  const size_t per_part = protocol::kSnapshotHeaderBytes + (sealed ? protocol::kAeadTagBytes : 0);
  return e.bytes() + e.parts.size() * per_part;
}

}  // namespace

void Server::Impl::on_frame() {
  Frame frame;
  {
    const std::lock_guard lock(frame_mutex);
    frame_posted = false;
    if (!frame_slot) return;
    frame = std::move(*frame_slot);
    frame_slot.reset();
  }
  if (stopping || !frame.view) return;
  last_tick = frame.tick;
  detail::AtomicCounters::add(counters.snapshot_ticks);
  cache.clear();
  detail::DatagramBatch batch(udp.native_handle(), counters);
  for (auto& [id, s] : sessions) {
    if (s->state == detail::UdpState::Streaming) send_snapshot(*s, frame, batch);
  }
  batch.flush();
  cache.clear();  // the encodings die with the frame; the views live on in the rings
}

void Server::Impl::send_snapshot(detail::Session& s, const Frame& frame,
                                 detail::DatagramBatch& batch) {
  const auto now = Clock::now();
  s.bucket.refill(now);
  const double budget = s.bucket.tokens();
  if (budget <= 0) {
    detail::AtomicCounters::add(counters.budget_skips);  // still paying for the last one
    return;
  }
  const detail::SentSnapshot* base = s.newest_acked();
  const protocol::View* base_view = base ? base->view.get() : nullptr;

  detail::EncodedPtr enc;
  protocol::ViewPtr target;
  bool shared = false;
  const double per_snapshot = static_cast<double>(config.budget_bps) / config.snapshot_rate;
  // The budget is short when even the shared view, at a reduced rate, costs too much.
  const double shared_limit = per_snapshot / kMinSharedRate;
  if (!s.viewport) {
    double cost = 0;
    if (!base || base->shared) {
      // Likely in the cache already (other clients acked the same baseline): ask it.
      enc = cache.get(base_view, *frame.view, frame.tick_time_us);
      cost = static_cast<double>(wire_bytes(*enc, config.encrypt) * 8);
    } else {
      // The baseline is this client's own view: the encoding would be ours alone, so only
      // make it if the estimate says it fits.
      const double per_agent = s.bits_per_agent > 0 ? s.bits_per_agent : kGuessBitsPerAgent;
      cost = static_cast<double>(frame.view->agents.size()) * per_agent;
    }
    if (cost <= budget) {
      shared = true;
      if (!enc) enc = cache.get(base_view, *frame.view, frame.tick_time_us);
    } else if (cost <= shared_limit) {
      // A little over: wait for the bucket rather than build a view of its own. Fewer
      // snapshots, but the shared bytes, so the encoding cost stays per baseline.
      detail::AtomicCounters::add(counters.budget_skips);
      return;
    }
  }
  if (shared) {
    target = frame.view;
    if (enc->agents > 0) {
      s.bits_per_agent = ewma(s.bits_per_agent, static_cast<double>(enc->payload_bits) /
                                                    static_cast<double>(enc->agents));
    }
  } else {
    const double allowed = std::min(budget, per_snapshot) * kFillFraction;
    const double per_fresh = s.bits_per_fresh > 0 ? s.bits_per_fresh : kGuessBitsPerFresh;
    detail::InterestRequest req;
    req.frame = frame.view.get();
    req.baseline = base_view;
    req.viewport = s.viewport;
    req.leader = s.leader;
    req.max_fresh = static_cast<size_t>(std::max(0.0, std::floor(allowed / per_fresh)));
    auto built = s.interest.build(quant, req);
    target = std::move(built.view);
    enc = cache.get(base_view, *target, frame.tick_time_us);
    detail::AtomicCounters::add(counters.per_client_views);
    if (built.fresh > 0) {
      s.bits_per_fresh = ewma(s.bits_per_fresh, static_cast<double>(enc->payload_bits) /
                                                    static_cast<double>(built.fresh));
    }
  }

  const uint16_t seq = s.next_seq++;
  size_t bytes = 0;
  for (const auto& part : enc->parts) {
    protocol::SnapshotPacketHeader h;
    h.session_id = s.id;
    h.packet = s.next_packet++;
    h.seq = seq;
    h.baseline_seq = base ? base->seq : protocol::kNoBaselineSeq;
    h.ack_packet = s.replay.highest();
    if (config.encrypt) {
      const auto sealed = protocol::write_sealed_snapshot(s.key, h, part);
      if (sealed.size() > protocol::kMaxDatagramBytes) {
        detail::AtomicCounters::add(counters.send_drops);  // never: parts are ≤ 1100 bytes
        continue;
      }
      batch.add(s.endpoint, sealed);
      bytes += sealed.size();
    } else {
      const auto head = protocol::write_snapshot_header(h);
      if (head.size() + part.size() > protocol::kMaxDatagramBytes) {
        detail::AtomicCounters::add(counters.send_drops);
        continue;
      }
      batch.add(s.endpoint, head, part);  // part bytes shared, alive until the flush
      bytes += head.size() + part.size();
    }
  }
  if (!base) detail::AtomicCounters::add(counters.full_snapshots);
  s.bucket.spend(static_cast<double>(bytes) * 8.0);

  s.ring.push_back({seq, frame.tick, std::move(target), shared, now, false});
  while (s.ring.size() > config.baseline_window) s.ring.pop_front();
}

}  // namespace throng::net
