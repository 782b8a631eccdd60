// SnapshotReceiver: parts in any order, duplicates, losses, baselines kept and retired, header-
// only mode, corrupt parts; all against the real codec (protocol::encode_snapshot).

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "snapshot_receiver.hpp"
#include "support/quantization.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"

namespace {

using throng::client::detail::Completed;
using throng::client::detail::ReceiverCounters;
using throng::client::detail::SnapshotReceiver;
using throng::protocol::AgentState;
using throng::protocol::Drop;
using throng::protocol::kNoBaselineSeq;
using throng::protocol::Quantization;
using throng::protocol::SnapshotPacketHeader;
using throng::protocol::View;

Quantization plaza() {
  return throng::test::plaza_quantization();
}

// A world of `n` agents (ids 1..n, some gaps) walking in straight lines.
View world(uint32_t tick, size_t n, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pos(100, 2700), vel(-70, 70);
  View v;
  v.tick = tick;
  uint32_t id = 1;
  for (size_t i = 0; i < n; ++i, id += 1 + (i % 7 == 0 ? 1 : 0)) {
    AgentState a;
    a.id = id;
    a.vx = static_cast<int16_t>(vel(rng));
    a.vy = static_cast<int16_t>(vel(rng));
    // Position at `tick` on a straight path (so deltas between ticks are small), inside the
    // scene: the wire clamps positions to the bounds.
    const int t = static_cast<int>(tick);
    a.x = static_cast<uint16_t>(std::clamp(pos(rng) + a.vx * t / 30, 0, 3999));
    a.y = static_cast<uint16_t>(std::clamp(pos(rng) + a.vy * t / 30, 0, 2999));
    a.heading = static_cast<uint16_t>(i % throng::protocol::kHeadingSteps);
    a.team = static_cast<uint8_t>(i % 3);
    v.agents.push_back(a);
  }
  return v;
}

SnapshotPacketHeader header(uint16_t seq, uint16_t baseline_seq = kNoBaselineSeq) {
  SnapshotPacketHeader h;
  h.session_id = 1;
  h.packet = seq;
  h.seq = seq;
  h.baseline_seq = baseline_seq;
  return h;
}

// The encoder's output, including `view`: the target as a decoder reconstructs it (kept
// agents' velocities and headings are derived on both sides, not sent), which is what a
// receiver must hold afterwards and what later deltas must be coded against.
throng::protocol::EncodedSnapshot encode_snapshot(const View* baseline, const View& target) {
  return throng::protocol::encode_snapshot(plaza(), baseline, target, 1'000'000ull * target.tick);
}

std::vector<std::vector<uint8_t>> encode(const View* baseline, const View& target) {
  return encode_snapshot(baseline, target).parts;
}

// What the codec sends exactly (SPEC.md §5.1): ids, positions, kind, team and flags. "" when
// `decoded` has `target`'s agents that way, else the first difference.
std::string exact_fields_differ(const std::vector<AgentState>& decoded, const View& target) {
  if (decoded.size() != target.agents.size()) {
    return std::to_string(decoded.size()) + " agents, not " + std::to_string(target.agents.size());
  }
  for (size_t i = 0; i < decoded.size(); ++i) {
    const auto& a = decoded[i];
    const auto& b = target.agents[i];
    if (a.id != b.id || a.x != b.x || a.y != b.y || a.kind != b.kind || a.team != b.team ||
        a.flags != b.flags) {
      return "agent " + std::to_string(b.id) + " differs";
    }
  }
  return {};
}

struct Feed {
  explicit Feed(SnapshotReceiver& receiver) : r(receiver) {}
  SnapshotReceiver& r;
  std::vector<AgentState> pushed;
  std::vector<uint32_t> removed;
  std::optional<Completed> last;
  int completions = 0;

  void operator()(uint16_t seq, uint16_t baseline_seq, const std::vector<uint8_t>& part) {
    auto done =
        r.on_part(header(seq, baseline_seq), part, part.size() + 27,
                  [this](uint32_t, std::span<const AgentState> a, std::span<const uint32_t> gone) {
                    pushed.insert(pushed.end(), a.begin(), a.end());
                    removed.insert(removed.end(), gone.begin(), gone.end());
                  });
    if (done) {
      last = done;
      ++completions;
    }
  }
};

TEST(ClientReceiver, FullSnapshotInManyPartsCompletesInAnyOrder) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  const View target = world(60, 3000);
  const auto full = encode_snapshot(nullptr, target);
  auto parts = full.parts;
  ASSERT_GT(parts.size(), 2u) << "the test needs a multi-part snapshot";
  std::reverse(parts.begin(), parts.end());
  for (size_t i = 0; i < parts.size(); ++i) {
    feed(5, kNoBaselineSeq, parts[i]);
    if (i + 1 < parts.size()) {
      EXPECT_EQ(feed.completions, 0);
    }
  }
  ASSERT_EQ(feed.completions, 1);
  ASSERT_TRUE(feed.last->view);
  // The encoder's reconstruction; a full snapshot is all adds, so that is the target's ids,
  // positions, attributes and (given) velocities.
  EXPECT_EQ(feed.last->view->agents, full.view->agents);
  EXPECT_EQ(exact_fields_differ(feed.last->view->agents, target), "");
  for (size_t i = 0; i < target.agents.size() && i < feed.last->view->agents.size(); ++i) {
    EXPECT_EQ(feed.last->view->agents[i].vx, target.agents[i].vx) << i;
    EXPECT_EQ(feed.last->view->agents[i].vy, target.agents[i].vy) << i;
  }
  EXPECT_EQ(feed.last->seq, 5);
  EXPECT_EQ(feed.last->tick, 60u);
  EXPECT_EQ(feed.last->tick_time_us, 60'000'000u);
  EXPECT_EQ(feed.pushed.size(), target.agents.size());
  EXPECT_TRUE(r.acks().any());
  EXPECT_EQ(r.acks().ack(), 5);
  EXPECT_EQ(c.snapshots, 1u);
  EXPECT_EQ(c.full_snapshots, 1u);
  EXPECT_EQ(c.parts, parts.size());
  EXPECT_EQ(c.snapshot_agents, target.agents.size());
  EXPECT_EQ(c.decode_errors, 0u);
  EXPECT_EQ(c.verify_failures, 0u);
  EXPECT_EQ(r.latest(), feed.last->view);

  // The same parts again are duplicates of a complete snapshot.
  for (const auto& p : parts) feed(5, kNoBaselineSeq, p);
  EXPECT_EQ(feed.completions, 1);
  EXPECT_EQ(c.duplicates, parts.size());
}

TEST(ClientReceiver, DeltaAgainstAStoredBaselineWithAddsAndRemoves) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  const auto full = encode_snapshot(nullptr, world(60, 500));
  for (const auto& p : full.parts) feed(10, kNoBaselineSeq, p);
  ASSERT_EQ(feed.completions, 1);
  const View& base = *full.view;  // what the receiver holds: the delta is coded against it

  View next = world(62, 500);
  // Remove every tenth agent, add two new ones at the end.
  std::vector<uint32_t> gone;
  std::vector<AgentState> kept;
  for (size_t i = 0; i < next.agents.size(); ++i) {
    if (i % 10 == 3) {
      gone.push_back(next.agents[i].id);
    } else {
      kept.push_back(next.agents[i]);
    }
  }
  AgentState extra = kept.back();
  extra.id += 100;
  kept.push_back(extra);
  extra.id += 1;
  kept.push_back(extra);
  next.agents = kept;

  feed.pushed.clear();
  const auto delta = encode_snapshot(&base, next);
  for (const auto& p : delta.parts) feed(11, 10, p);
  ASSERT_EQ(feed.completions, 2);
  // Exactly the encoder's reconstruction, velocities and headings included; and the target's
  // ids, positions and attributes (its kept agents' velocities are derived, not the target's).
  EXPECT_EQ(feed.last->view->agents, delta.view->agents);
  EXPECT_EQ(feed.pushed, delta.view->agents);
  EXPECT_EQ(exact_fields_differ(feed.last->view->agents, next), "");
  std::sort(feed.removed.begin(), feed.removed.end());
  EXPECT_EQ(feed.removed, gone);
  EXPECT_EQ(c.full_snapshots, 1u);
  EXPECT_EQ(r.acks().ack(), 11);
  EXPECT_EQ(r.acks().bits() & 1u, 1u);  // 10 acked too
}

TEST(ClientReceiver, ANewerBaselineRetiresOlderViews) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  View v[4];
  for (int i = 0; i < 4; ++i) v[i] = world(static_cast<uint32_t>(60 + 2 * i), 200);
  // Each delta is coded against the baseline as the receiver decoded it (EncodedSnapshot::view).
  const auto e1 = encode_snapshot(nullptr, v[0]);
  for (const auto& p : e1.parts) feed(1, kNoBaselineSeq, p);
  for (const auto& p : encode(e1.view.get(), v[1])) feed(2, 1, p);
  const auto e3 = encode_snapshot(e1.view.get(), v[2]);
  for (const auto& p : e3.parts) feed(3, 1, p);
  EXPECT_EQ(r.stored_views(), 3u);
  // The server moves its baseline to 3: views 1 and 2 can never be used again.
  const auto e4 = encode_snapshot(e3.view.get(), v[3]);
  for (const auto& p : e4.parts) feed(4, 3, p);
  EXPECT_EQ(feed.completions, 4);
  ASSERT_TRUE(feed.last->view);
  EXPECT_EQ(feed.last->view->agents, e4.view->agents);
  EXPECT_EQ(r.stored_views(), 2u);  // 3 and 4
  // A reordered part coded against retired view 1 is late, not an error.
  auto late = encode(e1.view.get(), v[3]);
  feed(5, 1, late.front());
  EXPECT_EQ(c.late_parts, 1u);
  EXPECT_EQ(c.decode_errors, 0u);
  // A baseline never received is an error.
  feed(6, 40, encode(e4.view.get(), v[3]).front());
  EXPECT_EQ(c.drops[static_cast<size_t>(Drop::NoBaseline)], 1u);
  EXPECT_EQ(c.decode_errors, 1u);
}

TEST(ClientReceiver, ABaselineWithTheWrongTickIsRefused) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  const View a = world(60, 100);
  for (const auto& p : encode(nullptr, a)) feed(1, kNoBaselineSeq, p);
  // Coded against a view of tick 30 the client never had, but labelled with seq 1.
  const View other = world(30, 100);
  feed(2, 1, encode(&other, world(62, 100)).front());
  EXPECT_EQ(c.drops[static_cast<size_t>(Drop::NoBaseline)], 1u);
  EXPECT_EQ(feed.completions, 1);
}

TEST(ClientReceiver, LostPartsCountAsMissedOnceTheirSnapshotIsGivenUp) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  const View v = world(60, 3000);
  const auto parts = encode(nullptr, v);
  ASSERT_GT(parts.size(), 1u);
  // Snapshot 1 loses its last part; 2 and 3 arrive whole; 4 never arrives at all; 5 whole.
  for (size_t i = 0; i + 1 < parts.size(); ++i) feed(1, kNoBaselineSeq, parts[i]);
  for (const uint16_t seq : {uint16_t{2}, uint16_t{3}, uint16_t{5}}) {
    for (const auto& p : parts) feed(seq, kNoBaselineSeq, p);
  }
  EXPECT_EQ(feed.completions, 3);
  EXPECT_EQ(c.expected, 5u);
  EXPECT_EQ(r.pending(), 1u);  // 1 may still complete
  EXPECT_EQ(r.missed(), 1u);   // 4
  // 40 more snapshots: 1 falls out of the window and is given up.
  for (uint16_t seq = 6; seq < 46; ++seq) feed(seq, kNoBaselineSeq, parts.front());
  for (const auto& p : parts) feed(46, kNoBaselineSeq, p);
  EXPECT_EQ(c.expected, 46u);
  EXPECT_EQ(c.snapshots, 4u);
  EXPECT_LE(r.pending(), SnapshotReceiver::kMaxPending);
  EXPECT_GE(r.missed(), 46u - 4u - SnapshotReceiver::kMaxPending);
  // Snapshot 1 was given up: its last part, arriving now, completes nothing.
  feed(1, kNoBaselineSeq, parts.back());
  EXPECT_EQ(feed.completions, 4);
  EXPECT_EQ(c.late_parts, 1u);
}

TEST(ClientReceiver, HeaderOnlyModeAcksWithoutDecoding) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), false, c);
  Feed feed(r);
  const View v0 = world(60, 2000), v1 = world(62, 2000);
  for (const auto& p : encode(nullptr, v0)) feed(1, kNoBaselineSeq, p);
  // A delta against a baseline a header-only client never decoded: still acked.
  for (const auto& p : encode(&v0, v1)) feed(2, 1, p);
  EXPECT_EQ(feed.completions, 2);
  EXPECT_EQ(r.acks().ack(), 2);
  EXPECT_FALSE(feed.last->view);
  EXPECT_TRUE(feed.pushed.empty());
  EXPECT_EQ(c.decoded_agents, 0u);
  EXPECT_EQ(r.stored_views(), 0u);
  EXPECT_EQ(c.full_snapshots, 1u);
  EXPECT_GT(c.snapshot_bytes, 0u);
}

TEST(ClientReceiver, PartsDisagreeingWithTheirSnapshotAreDropped) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  const auto a = encode(nullptr, world(60, 3000));
  const auto b = encode(nullptr, world(90, 3000, 2));
  ASSERT_GT(a.size(), 1u);
  feed(1, kNoBaselineSeq, a[0]);
  feed(1, kNoBaselineSeq, b[1]);  // same seq, another tick
  EXPECT_EQ(c.drops[static_cast<size_t>(Drop::BadValue)], 1u);
  // A packet header that says delta over a full part, or the reverse.
  feed(2, 7, a[0]);
  EXPECT_EQ(c.drops[static_cast<size_t>(Drop::BadValue)], 2u);
  EXPECT_EQ(feed.completions, 0);
}

TEST(ClientReceiver, CorruptPartsNeverCrashAndAreCounted) {
  ReceiverCounters c;
  SnapshotReceiver r(plaza(), true, c);
  Feed feed(r);
  const View v = world(60, 800);
  const auto parts = encode(nullptr, v);
  std::mt19937 rng(7);
  uint64_t tried = 0;
  for (uint16_t seq = 1; seq < 200; ++seq) {
    auto p = parts[seq % parts.size()];
    std::uniform_int_distribution<size_t> at(0, p.size() - 1);
    const int flips = 1 + seq % 4;
    for (int f = 0; f < flips; ++f) p[at(rng)] ^= static_cast<uint8_t>(1u << (seq % 8));
    if (seq % 5 == 0) p.resize(p.size() / 2);  // truncated
    feed(seq, kNoBaselineSeq, p);
    ++tried;
  }
  uint64_t dropped = 0;
  for (const auto d : c.drops) dropped += d;
  // Every part was accepted (a flip the format cannot detect), or dropped and counted.
  EXPECT_GE(c.parts + dropped + c.duplicates + c.late_parts, tried);
  EXPECT_GT(dropped, 0u);
  // Whatever completed still satisfies the view invariants, or was counted as a failure.
  if (r.latest()) {
    const auto& agents = r.latest()->agents;
    const bool sorted = std::adjacent_find(agents.begin(), agents.end(),
                                           [](const AgentState& x, const AgentState& y) {
                                             return x.id >= y.id;
                                           }) == agents.end();
    EXPECT_TRUE(sorted || c.verify_failures > 0);
  }
}

}  // namespace
