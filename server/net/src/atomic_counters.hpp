#pragma once
// The server's counters. Written by the network thread, read by anyone (Server::counters(),
// the status line): relaxed atomics, since each figure stands alone and no reader needs a
// consistent cut across them.

#include <array>
#include <atomic>
#include <cstdint>

#include "throng/net/server.hpp"

namespace throng::net::detail {

struct AtomicCounters {
  std::atomic<uint32_t> clients{0}, streaming{0}, ws_clients{0};
  std::array<std::atomic<uint32_t>, 4> clients_by_role{};
  std::atomic<uint64_t> track_sets{0}, track_sets_coalesced{0};
  std::atomic<uint64_t> datagrams_in{0}, datagrams_out{0}, bytes_in{0}, bytes_out{0};
  std::atomic<uint64_t> send_drops{0}, slow_disconnects{0}, ws_bad_messages{0};
  std::atomic<uint64_t> encodes{0}, encode_cache_hits{0}, full_snapshots{0};
  std::atomic<uint64_t> encode_ns{0}, snapshot_tick_ns{0};
  std::atomic<uint64_t> snapshot_ticks{0}, frames_coalesced{0}, budget_skips{0};
  std::atomic<uint64_t> per_client_views{0}, views_deferred{0};
  std::array<std::atomic<uint64_t>, protocol::kDropCount> drops{};
  std::array<std::atomic<uint64_t>, kWsRefusalCount> ws_refusals{};

  static void add(std::atomic<uint64_t>& c, uint64_t n = 1) {
    c.fetch_add(n, std::memory_order_relaxed);
  }
  void drop(protocol::Drop reason) {
    const auto i = static_cast<size_t>(reason);
    if (i < drops.size()) add(drops[i]);
  }

  void refuse(WsRefusal why) { add(ws_refusals[static_cast<size_t>(why)]); }

  [[nodiscard]] Counters read() const {
    constexpr auto r = std::memory_order_relaxed;
    Counters c;
    c.clients = clients.load(r);
    c.streaming = streaming.load(r);
    c.ws_clients = ws_clients.load(r);
    c.ws_bad_messages = ws_bad_messages.load(r);
    for (size_t i = 0; i < clients_by_role.size(); ++i)
      c.clients_by_role[i] = clients_by_role[i].load(r);
    c.track_sets = track_sets.load(r);
    c.track_sets_coalesced = track_sets_coalesced.load(r);
    c.datagrams_in = datagrams_in.load(r);
    c.datagrams_out = datagrams_out.load(r);
    c.bytes_in = bytes_in.load(r);
    c.bytes_out = bytes_out.load(r);
    c.send_drops = send_drops.load(r);
    c.slow_disconnects = slow_disconnects.load(r);
    c.encodes = encodes.load(r);
    c.encode_cache_hits = encode_cache_hits.load(r);
    c.full_snapshots = full_snapshots.load(r);
    c.encode_ms = static_cast<double>(encode_ns.load(r)) * 1e-6;
    c.snapshot_tick_ms = static_cast<double>(snapshot_tick_ns.load(r)) * 1e-6;
    c.snapshot_ticks = snapshot_ticks.load(r);
    c.frames_coalesced = frames_coalesced.load(r);
    c.budget_skips = budget_skips.load(r);
    c.per_client_views = per_client_views.load(r);
    c.views_deferred = views_deferred.load(r);
    for (size_t i = 0; i < drops.size(); ++i) c.drops[i] = drops[i].load(r);
    for (size_t i = 0; i < ws_refusals.size(); ++i) c.ws_refusals[i] = ws_refusals[i].load(r);
    return c;
  }
};

}  // namespace throng::net::detail
