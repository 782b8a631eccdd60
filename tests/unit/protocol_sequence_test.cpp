// Sequence arithmetic across the wrap, ack bitfields, the replay window and RTT smoothing.

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "throng/protocol/sequence.hpp"

namespace throng::protocol {
namespace {

TEST(Sequence, NewerAcrossTheWrap) {
  EXPECT_TRUE(seq_newer(1, 0));
  EXPECT_TRUE(seq_newer(0, 0xFFFF));
  EXPECT_TRUE(seq_newer(5, 0xFFF0));
  EXPECT_FALSE(seq_newer(0xFFF0, 5));
  EXPECT_FALSE(seq_newer(3, 3));
  EXPECT_TRUE(seq_newer(0x7FFF, 0));
  EXPECT_FALSE(seq_newer(0x8000, 0));
}

// Counting the seqs a sender used, one at a time and skipping 0xFFFF, gives the same span.
TEST(Sequence, SnapshotSeqsBetweenSkipsTheUnusedSeq) {
  EXPECT_EQ(snapshot_seqs_between(6, 5), 1);
  EXPECT_EQ(snapshot_seqs_between(0xFFFE, 0xFFFD), 1);
  EXPECT_EQ(snapshot_seqs_between(0, 0xFFFE), 1);
  EXPECT_EQ(snapshot_seqs_between(0, 0xFFFF), 1);  // a peer that did use 0xFFFF
  for (uint32_t older = 0xFF00; older < 0x10010; ++older) {
    auto seq = static_cast<uint16_t>(older);
    if (seq == 0xFFFF) continue;
    for (uint16_t steps = 1; steps <= 40; ++steps) {
      seq = seq == 0xFFFE ? 0 : static_cast<uint16_t>(seq + 1);
      EXPECT_EQ(snapshot_seqs_between(seq, static_cast<uint16_t>(older)), steps) << older;
    }
  }
}

// Reference: the set of received sequence numbers, checked against ack/bits after every step.
TEST(Sequence, AckStateMatchesTheSetOfReceivedNumbers) {
  std::mt19937 rng(3);
  AckState a;
  std::set<uint32_t> got;  // unwrapped
  uint32_t base = 0xFFF0;  // start near the wrap
  uint32_t newest = 0;
  bool any = false;
  for (int i = 0; i < 3000; ++i) {
    const uint32_t s = base + static_cast<uint32_t>(rng() % 40);  // loss, reorder and duplicates
    if (rng() % 4 == 0) base += 1 + static_cast<uint32_t>(rng() % 3);
    a.received(static_cast<uint16_t>(s));
    got.insert(s);
    if (!any || s > newest) newest = s;
    any = true;
    ASSERT_EQ(a.ack(), static_cast<uint16_t>(newest));
    for (uint32_t n = 0; n < 32; ++n) {
      const bool want = newest >= n + 1 && got.count(newest - 1 - n) != 0;
      ASSERT_EQ(((a.bits() >> n) & 1u) != 0, want) << "step " << i << " bit " << n;
      ASSERT_EQ(acked_by(static_cast<uint16_t>(newest - 1 - n), a.ack(), a.bits()), want);
    }
  }
}

TEST(Sequence, AckJumpOfExactly32And33) {
  AckState a;
  a.received(10);
  a.received(42);
  EXPECT_EQ(a.bits(), 1u << 31);
  AckState b;
  b.received(10);
  b.received(43);
  EXPECT_EQ(b.bits(), 0u);
  EXPECT_TRUE(acked_by(42, 42, 0));
  EXPECT_FALSE(acked_by(9, 42, 0xFFFFFFFFu));   // 33 back
  EXPECT_FALSE(acked_by(43, 42, 0xFFFFFFFFu));  // ahead of the ack
}

TEST(Sequence, ReplayWindowAcceptsEachNumberOnceWithinTheWindow) {
  std::mt19937_64 rng(11);
  ReplayWindow w;
  std::set<uint64_t> seen;
  uint64_t highest = 0;
  for (int i = 0; i < 20000; ++i) {
    const uint64_t s = 1000 + (rng() % 3 == 0 ? i * 2 : i * 2 - (rng() % 400));
    const bool fresh = seen.count(s) == 0 && (seen.empty() || s + ReplayWindow::kWidth > highest);
    ASSERT_EQ(w.accept(s), fresh) << "step " << i << " seq " << s;
    if (fresh) {
      seen.insert(s);
      highest = std::max(highest, s);
    }
  }
  EXPECT_EQ(w.highest(), highest);
}

TEST(Sequence, ReplayWindowEdges) {
  ReplayWindow w;
  EXPECT_TRUE(w.accept(1000));
  EXPECT_FALSE(w.accept(1000));
  EXPECT_TRUE(w.accept(1000 - 255));
  EXPECT_FALSE(w.accept(1000 - 256));
  EXPECT_TRUE(w.accept(1000 + 64));  // word-aligned shift
  EXPECT_FALSE(w.accept(1000));
  EXPECT_FALSE(w.accept(1000 - 255 + 64 - 64));  // slid out of the window
  EXPECT_TRUE(w.accept(1'000'000));              // jump clears everything
  EXPECT_TRUE(w.accept(1'000'000 - 1));
  EXPECT_FALSE(w.accept(1'000'000 - 1));
}

TEST(Sequence, RttFollowsRfc6298) {
  RttEstimator r;
  EXPECT_FALSE(r.any());
  r.sample(100);
  EXPECT_DOUBLE_EQ(r.srtt_ms(), 100);
  EXPECT_DOUBLE_EQ(r.rttvar_ms(), 50);
  r.sample(200);
  EXPECT_DOUBLE_EQ(r.rttvar_ms(), 0.75 * 50 + 0.25 * 100);
  EXPECT_DOUBLE_EQ(r.srtt_ms(), 0.875 * 100 + 0.125 * 200);
  r.sample(-1);
  r.sample(std::numeric_limits<double>::quiet_NaN());
  EXPECT_DOUBLE_EQ(r.srtt_ms(), 112.5);
  for (int i = 0; i < 200; ++i) r.sample(20);
  EXPECT_NEAR(r.srtt_ms(), 20, 0.01);
  EXPECT_NEAR(r.rttvar_ms(), 0, 0.01);
}

}  // namespace
}  // namespace throng::protocol
