#pragma once
// Reassembles snapshot parts into complete snapshots (protocol/SPEC.md §5): the client half of
// the baseline scheme. No sockets and no clock: bytes of authenticated snapshot packets in,
// decoded agents and completed snapshots out, every refusal counted by its Drop reason.
//
// Decode mode keeps the complete views the server may still use as baselines: the server
// encodes against the newest snapshot this client acked that is still in its ring, and that
// choice only moves forward, so once a packet names baseline seq b every view older than b is
// dead. Header-only mode (load-test bots) reads part headers, counts parts per sequence number
// and acks complete snapshots without decoding a single agent.

#include <array>
#include <bitset>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "throng/protocol/expected.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/sequence.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::client::detail {

// Counters that survive reconnects (the Session keeps one set and hands it to each receiver).
struct ReceiverCounters {
  uint64_t parts = 0;            // parts accepted
  uint64_t snapshots = 0;        // complete snapshots
  uint64_t expected = 0;         // distinct sequence numbers the server has sent (gaps too)
  uint64_t decoded_agents = 0;   // agents decoded from parts
  uint64_t full_snapshots = 0;   // complete snapshots without a baseline
  uint64_t duplicates = 0;       // parts of snapshots already complete, or seen twice
  uint64_t late_parts = 0;       // parts too old to matter (the server moved past them)
  uint64_t decode_errors = 0;    // parts or snapshots that should have decoded and did not
  uint64_t verify_failures = 0;  // complete views that break the protocol's invariants
  uint64_t snapshot_bytes = 0;   // datagram bytes of the parts of complete snapshots
  uint64_t snapshot_agents = 0;  // agents in complete decoded snapshots
  std::array<uint64_t, protocol::kDropCount> drops{};
  void drop(protocol::Drop d) { ++drops[static_cast<size_t>(d)]; }
};

struct Completed {
  uint16_t seq = 0;
  uint32_t tick = 0;
  uint64_t tick_time_us = 0;
  protocol::ViewPtr view;  // decode mode
};

class SnapshotReceiver {
public:
  // Decoded agents of one part at `tick`, and the ids in its range that left the world.
  using PartSink = std::function<void(uint32_t tick, std::span<const protocol::AgentState>,
                                      std::span<const uint32_t> removed)>;

  // Views kept as possible baselines (the server's ring holds 32).
  static constexpr size_t kMaxViews = 40;
  // Incomplete snapshots kept waiting for their other parts.
  static constexpr size_t kMaxPending = 12;
  // A part whose sequence number trails the newest complete one by more than this is late.
  static constexpr uint16_t kMaxAge = 32;
  // Sanity bound on a view's size (the protocol's ids are 32-bit, worlds are far smaller).
  static constexpr size_t kMaxSaneAgents = size_t{1} << 20;

  SnapshotReceiver(const protocol::Quantization& q, bool decode, ReceiverCounters& counters);

  // One snapshot part from an authenticated packet. `datagram_bytes`: its size on the wire.
  // Returns the snapshot it completed, if any (ack it now).
  std::optional<Completed> on_part(const protocol::SnapshotPacketHeader& header,
                                   std::span<const uint8_t> part, size_t datagram_bytes,
                                   const PartSink& sink = {});

  [[nodiscard]] const protocol::AckState& acks() const { return acks_; }
  [[nodiscard]] protocol::ViewPtr latest() const { return latest_; }
  [[nodiscard]] size_t pending() const { return pending_.size(); }
  [[nodiscard]] size_t stored_views() const { return views_.size(); }
  // Snapshots the server sent (over every connection that shared the counters) that did not
  // complete and are no longer waited for.
  [[nodiscard]] uint64_t missed() const;

private:
  struct Pending {
    uint16_t seq = 0;
    uint16_t baseline_seq = protocol::kNoBaselineSeq;
    protocol::PartHeader first;  // tick, baseline tick, time, count: all parts must agree
    std::bitset<256> have;
    uint32_t received = 0;
    uint64_t bytes = 0;
    protocol::ViewPtr baseline;  // decode mode; null for a full snapshot
    std::vector<protocol::DecodedPart> parts;
  };
  struct Stored {
    uint16_t seq = 0;
    protocol::ViewPtr view;
  };

  Pending* find_pending(uint16_t seq);
  Pending* start_pending(const protocol::SnapshotPacketHeader& h, const protocol::PartHeader& ph);
  bool resolve_baseline(Pending& p);
  void note_seen(uint16_t seq);
  std::optional<Completed> complete(Pending& p);
  void store(uint16_t seq, protocol::ViewPtr view);
  bool verify(const protocol::View& view) const;
  void erase_pending(uint16_t seq);
  void forget_old_pending();

  protocol::Quantization q_;
  bool decode_;
  ReceiverCounters& c_;
  protocol::AckState acks_;
  bool any_seen_ = false;
  uint16_t highest_seen_ = 0;
  bool any_baseline_ = false;
  uint16_t newest_baseline_ = 0;  // newest baseline seq the server has used
  std::vector<Pending> pending_;
  std::vector<Stored> views_;  // oldest first
  protocol::ViewPtr latest_;
  uint16_t latest_seq_ = 0;
  std::vector<uint32_t> removed_;  // scratch
};

}  // namespace throng::client::detail
