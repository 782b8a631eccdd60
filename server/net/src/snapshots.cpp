// Snapshots out. On each snapshot tick, for every streaming client: pick its baseline
// (baselines.cpp), decide what it gets, encode through the frame's cache, and queue each part
// as the client's header + the shared part bytes for one sendmmsg batch.
//
// What a client gets:
//  - the shared view of the whole world, when it has no viewport and its budget affords it
//    at half the snapshot rate or more. A little over budget, it skips snapshots while its
//    bucket refills and keeps the shared bytes, since a view of its own is an encoding of
//    its own: a crowd slightly too big for everyone's budget would otherwise cost one encode
//    per client;
//  - otherwise a view of its own (interest.hpp): viewport, or a budget that is really short.
//    Those cost an encode each, so a frame spends at most kOwnViewsMsPerFrame on them; the
//    clients left over wait for the next frame, and are served first then.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include "server_impl.hpp"
#include "throng/protocol/version.hpp"
#include "ws_connection.hpp"

namespace throng::net {

using detail::Clock;

namespace {

// First guess of coded bits per fresh agent in a view of its own, until the client's own
// encodes say better (a delta or a full agent).
constexpr double kGuessBitsPerFresh = 48.0;
// A client on views of its own tries the way back every this many frames.
constexpr uint32_t kProbeEvery = 15;
constexpr double kDebtSeconds = 2.0;
constexpr double kEstimateGain = 0.25;  // EWMA weight of the newest sample
// A client's own view is filled to this fraction of the bits it may spend, since the
// estimate is an average and held agents cost a little too.
constexpr double kFillFraction = 0.9;
// The shared view is kept while affordable at this fraction of the snapshot rate or more
// (15 Hz at 30 Hz: still two snapshots per 100 ms of interpolation delay).
constexpr double kMinSharedRate = 0.5;
constexpr double kRateMargin = 0.97;  // picks slightly fewer frames than affordable
// Network-thread time per frame for views of their own (a third of a 30 Hz frame).
constexpr double kOwnViewsMsPerFrame = 10.0;
// Snapshots a WebSocket client keeps for baselines (SPEC.md §11).
constexpr size_t kWsBaselines = 32;

double ewma(double old, double sample) {
  return old <= 0 ? sample : old + kEstimateGain * (sample - old);
}

// Wire bytes of an encoding sent to one client: its header per part (and tag when sealed;
// channel byte and WebSocket frame header on a WebSocket).
size_t wire_bytes(const detail::Session& s, const protocol::EncodedSnapshot& e, bool sealed) {
  const size_t per_part = protocol::kSnapshotHeaderBytes + (sealed ? protocol::kAeadTagBytes : 0);
  if (s.transport != detail::Transport::WebSocket) return e.bytes() + e.parts.size() * per_part;
  size_t total = 0;  // the frame header's size depends on each message's
  for (const auto& part : e.parts) total += detail::ws_message_cost(per_part + part.size());
  return total;
}

// How long a full snapshot may take to be acknowledged before another is sent: a
// retransmission timeout in the manner of RFC 6298 (srtt + 4 rttvar), at least a frame or
// two, at most half a second.
Clock::duration full_wait(const detail::Session& s) {
  const double ms = s.rtt.any() ? s.rtt.srtt_ms() + 4.0 * s.rtt.rttvar_ms() : 250.0;
  return std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double, std::milli>(std::clamp(ms, 50.0, 500.0)));
}

// FNV-1a over every field of every agent (not the padding): only to find candidates for an
// exact comparison.
uint64_t view_hash(const protocol::View& v) {
  uint64_t h = 1469598103934665603ull;
  const auto mix = [&](uint64_t x) {
    h ^= x;
    h *= 1099511628211ull;
  };
  for (const auto& a : v.agents) {
    mix(a.id);
    mix((uint64_t{a.x} << 16) | a.y);
    mix((uint64_t{static_cast<uint16_t>(a.vx)} << 16) | static_cast<uint16_t>(a.vy));
    mix((uint64_t{a.heading} << 24) | (uint64_t{a.kind} << 16) | (uint64_t{a.team} << 8) | a.flags);
  }
  return h;
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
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
  const auto t0 = Clock::now();
  frame_ticks = frame.tick > last_tick ? frame.tick - last_tick : ticks_per_snapshot;
  last_tick = frame.tick;
  detail::AtomicCounters::add(counters.snapshot_ticks);
  count_baselines();
  order.clear();
  bool any_shared_candidate = false;  // someone without a viewport needs the usual cost
  for (auto& [id, s] : sessions) {
    if (s->state != detail::UdpState::Streaming) continue;
    order.push_back(s.get());
    any_shared_candidate = any_shared_candidate || !s->viewport;
  }
  own_views_ms = 0;
  // One batch for the life of the server: its buffers (thousands of datagrams a frame at
  // 1,000 clients) keep their capacity instead of being reallocated every frame.
  if (!frame_batch)
    frame_batch = std::make_unique<detail::DatagramBatch>(udp.native_handle(), counters);
  detail::DatagramBatch& batch = *frame_batch;
  // Round robin: start where the last frame ran out of time for views of their own.
  const size_t n = order.size();
  const size_t start = n > 0 ? first_in_line % n : 0;
  std::optional<size_t> first_deferred;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = (start + k) % n;
    if (!send_snapshot(*order[i], frame, batch) && !first_deferred) first_deferred = i;
  }
  first_in_line = first_deferred.value_or(start);
  batch.flush();
  if (any_shared_candidate) learn_usual_cost(frame);  // else nobody reads the estimate
  prev_frame_view = frame.view;
  cache.clear();  // the encodings die with the frame; the views live on in the rings
  canon_of.clear();
  canon_views.clear();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
  detail::AtomicCounters::add(counters.snapshot_tick_ns, static_cast<uint64_t>(ns));
}

// The usual cost of a shared delta, per agent, over one frame: learnt from the clients on
// the shared baselines for free, or, when none gave a sample lately, from a reference encode
// of the last frame against this one (what a client in step would be sent).
void Server::Impl::learn_usual_cost(const Frame& frame) {
  // After the clients: only if none of them was a sample lately.
  ++frames_since_usual;
  if (frames_since_usual >= kProbeEvery && prev_frame_view) {
    const auto e =
        protocol::encode_snapshot(quant, prev_frame_view.get(), *frame.view, frame.tick_time_us);
    detail::AtomicCounters::add(counters.encodes);  // it is an encode, and costs like one
    if (e.agents > 0) {
      shared_delta_bits_per_agent =
          ewma(shared_delta_bits_per_agent,
               static_cast<double>(e.payload_bits) / static_cast<double>(e.agents));
    }
    frames_since_usual = 0;
  }
}

// Clients whose histories differ hold different reconstructions of the same frame until
// the velocity filter forgets the difference (SPEC.md §5.8: 17 snapshots on the plaza);
// then their views are equal and they can share a baseline again. Per frame, each distinct
// reconstruction is hashed once and compared with the others; equal ones map to the first.
protocol::ViewPtr Server::Impl::canonical(const protocol::ViewPtr& view) {
  for (const auto& [raw, canon] : canon_of) {
    if (raw == view.get()) return canon;
  }
  const uint64_t h = view_hash(*view);
  for (const auto& [hash, canon] : canon_views) {
    if (hash == h && canon->agents == view->agents && canon->tick == view->tick) {
      canon_of.emplace_back(view.get(), canon);
      return canon;
    }
  }
  canon_views.emplace_back(h, view);
  canon_of.emplace_back(view.get(), view);
  return view;
}

// Whether a client without a viewport gets the shared view now (Send, with its encoding),
// waits for its bucket (Wait), or has a budget too short for it and gets a view of its own
// (Own).
Server::Impl::SharedDecision Server::Impl::shared_decision(detail::Session& s, const Frame& frame,
                                                           const detail::SentSnapshot* base,
                                                           double budget, double per_snapshot) {
  using K = SharedDecision::Kind;
  const auto cost_of = [&](const detail::EncodedPtr& e) {
    return static_cast<double>(wire_bytes(s, *e, sealed_for(s)) * 8);
  };
  // Short: the shared deltas' usual cost exceeds what the budget pays at half the rate.
  const double usual = static_cast<double>(frame.view->agents.size()) * shared_delta_bits_per_agent;
  if (usual > per_snapshot / kMinSharedRate) return {K::Own, nullptr};
  // One-off costs (a first full snapshot, the way back from views of its own) may borrow
  // this much budget and be paid back by skipping: cheaper than building the crowd up
  // piecemeal, and it puts the client on the shared baselines.
  const double debt_limit = kDebtSeconds * config.budget_bps;
  if (!base) {
    auto full = cache.get(nullptr, frame.view, frame.tick_time_us);  // shared by newcomers
    if (cost_of(full) > debt_limit) return {K::Own, nullptr};
    return {K::Send, std::move(full)};
  }
  if (!base->shared) {
    // Back from views of its own, now and then (the encoding is this client's alone).
    const uint32_t index = frame.tick / ticks_per_snapshot;
    if ((index + s.id) % kProbeEvery != 0) return {K::Own, nullptr};
    auto back = cache.get(base ? base->view : nullptr, frame.view, frame.tick_time_us);
    if (cost_of(back) > debt_limit) return {K::Own, nullptr};
    return {K::Send, std::move(back)};
  }
  const double frames = std::max(
      1.0, static_cast<double>(frame.tick - base->tick) / static_cast<double>(ticks_per_snapshot));
  // Affordable at a fraction r of the snapshot rate. Which frames the client takes follows
  // from r and the frame index, so clients on the same baseline take the same frames and stay
  // on the same baselines: one encode per baseline, not one per phase. The margin lets the
  // bucket fill for the frames picked; a client that waited longer than 1/r is due anyway.
  const double index = frame.tick / ticks_per_snapshot;
  const auto picks = [&](double per_frame) {
    const double r = per_frame <= per_snapshot ? 1.0 : per_snapshot / per_frame * kRateMargin;
    return r >= 1.0 || std::floor((index + 1) * r) > std::floor(index * r) ||
           frames >= 1.0 / r + 1.0;
  };
  // With the usual cost known, a frame this client skips needs no encode at all.
  if (usual > 0 && !picks(usual)) return {K::Wait, nullptr};
  // On the shared baselines: likely in the cache already (others acked the same baseline).
  const auto enc = cache.get(base ? base->view : nullptr, frame.view, frame.tick_time_us);
  if (enc->agents > 0 && frames <= 1.0) {  // a delta over one frame: a sample
    shared_delta_bits_per_agent =
        ewma(shared_delta_bits_per_agent,
             static_cast<double>(enc->payload_bits) / static_cast<double>(enc->agents));
    frames_since_usual = 0;
  }
  const double cost = cost_of(enc);
  if ((usual <= 0 && !picks(cost / frames)) || cost > budget) return {K::Wait, nullptr};
  return {K::Send, enc};
}

bool Server::Impl::send_snapshot(detail::Session& s, const Frame& frame,
                                 detail::DatagramBatch& batch) {
  const auto now = Clock::now();
  s.bucket.refill(now);
  const double budget = s.bucket.tokens();
  if (budget <= 0) {
    detail::AtomicCounters::add(counters.budget_skips);  // still paying for the last one
    return true;
  }
  const detail::SentSnapshot* base = choose_baseline(s);
  const protocol::View* base_view = base ? base->view.get() : nullptr;
  if (!base && !s.ring.empty() && s.ring.back().full && now - s.ring.back().sent < full_wait(s)) {
    return true;  // a full snapshot is on its way: another would only cost the same again
  }

  const double per_snapshot = static_cast<double>(config.budget_bps) / config.snapshot_rate;
  if (!s.viewport) {
    const SharedDecision d = shared_decision(s, frame, base, budget, per_snapshot);
    if (d.kind == SharedDecision::Kind::Wait) {
      detail::AtomicCounters::add(counters.budget_skips);
      return true;
    }
    if (d.kind == SharedDecision::Kind::Send) {
      transmit(s, d.enc, base, frame, true, batch);
      return true;
    }
  }

  // A view of its own.
  if (own_views_ms >= kOwnViewsMsPerFrame) {
    detail::AtomicCounters::add(counters.views_deferred);
    return false;
  }
  const auto t0 = Clock::now();
  const double allowed = std::min(budget, per_snapshot) * kFillFraction;
  const double per_fresh = s.bits_per_fresh > 0 ? s.bits_per_fresh : kGuessBitsPerFresh;
  detail::InterestRequest req;
  req.frame = frame.view.get();
  req.baseline = base_view;
  req.viewport = s.viewport;
  req.leader = s.leader;
  req.max_fresh = static_cast<size_t>(std::max(0.0, std::floor(allowed / per_fresh)));
  auto built = s.interest.build(quant, req);
  const auto enc = cache.get(base ? base->view : nullptr, built.view, frame.tick_time_us);
  detail::AtomicCounters::add(counters.per_client_views);
  if (built.fresh > 0) {
    s.bits_per_fresh = ewma(s.bits_per_fresh, static_cast<double>(enc->payload_bits) /
                                                  static_cast<double>(built.fresh));
  }
  transmit(s, enc, base, frame, false, batch);
  own_views_ms += ms_since(t0);
  return true;
}

void Server::Impl::transmit(detail::Session& s, const detail::EncodedPtr& encoded,
                            const detail::SentSnapshot* base, const Frame& frame, bool shared,
                            detail::DatagramBatch& batch) {
  const protocol::EncodedSnapshot& enc = *encoded;
  // 0xFFFF names no baseline (§4.6), so it is never a snapshot's seq: a snapshot coded
  // against one would read as full and be dropped (SPEC.md §6.1).
  const uint16_t seq = s.next_seq;
  s.next_seq = seq == protocol::kNoBaselineSeq - 1 ? 0 : static_cast<uint16_t>(seq + 1);
  size_t bytes = 0;
  protocol::SnapshotPacketHeader first;
  first.session_id = s.id;
  first.seq = seq;
  first.baseline_seq = base ? base->seq : protocol::kNoBaselineSeq;
  first.ack_packet = s.replay.highest();
  if (s.transport == detail::Transport::WebSocket) bytes = transmit_ws(s, encoded, first);
  for (size_t i = 0; s.transport == detail::Transport::Udp && i < enc.parts.size(); ++i) {
    const auto& part = enc.parts[i];
    protocol::SnapshotPacketHeader h = first;
    h.packet = s.next_packet++;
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
  const bool full = base == nullptr;
  if (base) {
    // The client now lets go of everything older than this baseline; so do we.
    const uint16_t keep = base->seq;  // `base` points into the ring: copy before popping
    while (!s.ring.empty() && s.ring.front().seq != keep) s.ring.pop_front();
  }
  // What the client will hold is what it decodes: the encoder's reconstruction (derived
  // velocities and headings), not the target (SPEC.md §5.4, §5.8). Clients sent the same
  // encoding share it, and with it their next baseline; reconstructions of this frame that
  // came out equal from different baselines are made one, so those clients share too.
  s.ring.push_back({seq, frame.tick, shared ? canonical(enc.view) : enc.view, shared, Clock::now(),
                    false, full});
  // A browser keeps the last kWsBaselines snapshots it decoded (SPEC.md §11), whatever the
  // window over UDP.
  const size_t window = s.transport == detail::Transport::WebSocket
                            ? std::min<size_t>(config.baseline_window, kWsBaselines)
                            : config.baseline_window;
  while (s.ring.size() > window) s.ring.pop_front();
}

size_t Server::Impl::transmit_ws(detail::Session& s, const detail::EncodedPtr& encoded,
                                 const protocol::SnapshotPacketHeader& first) {
  const auto ws = s.ws.lock();
  if (!ws) return 0;
  const protocol::EncodedSnapshot& enc = *encoded;
  // A part too big for a datagram is dropped and counted as over UDP (the page refuses it
  // as the §4 reader does). Here the whole snapshot stays back: its other parts could not be
  // decoded without it, yet their being written would count it as acknowledged.
  const size_t head_bytes = protocol::kSnapshotHeaderBytes;
  size_t oversized = 0;
  for (const auto& part : enc.parts) {
    if (head_bytes + part.size() > protocol::kMaxDatagramBytes) ++oversized;
  }
  if (oversized > 0) {
    detail::AtomicCounters::add(counters.send_drops, oversized);
    return 0;
  }
  size_t bytes = 0;
  for (size_t i = 0; i < enc.parts.size(); ++i) {
    protocol::SnapshotPacketHeader h = first;
    h.packet = s.next_packet++;
    const auto head = protocol::write_snapshot_header(h);
    // This client's header, and the part's bytes shared with every client sent the same
    // encoding (an aliasing pointer keeps the encoding alive until the write is done).
    auto own = std::make_shared<const std::vector<uint8_t>>(head.begin(), head.end());
    detail::FramePtr part(encoded, &enc.parts[i]);
    bytes += detail::ws_message_cost(own->size() + part->size());
    const bool last = i + 1 == enc.parts.size();
    // A full queue ends the connection (after this frame): the rest would go nowhere.
    if (!ws->send_datagram(std::move(own), std::move(part),
                           last ? std::optional<uint16_t>(first.seq) : std::nullopt)) {
      break;
    }
  }
  return bytes;
}

}  // namespace throng::net
