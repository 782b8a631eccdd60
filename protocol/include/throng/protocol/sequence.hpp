#pragma once
// Sequence numbers, acks and replay protection (SPEC.md §6).

#include <cstdint>

namespace throng::protocol {

// 16-bit snapshot sequence numbers wrap; `a` is newer than `b` when it is ahead by less than
// half the range (RFC 1982 serial number arithmetic).
constexpr bool seq_newer(uint16_t a, uint16_t b) {
  return a != b && static_cast<uint16_t>(a - b) < 0x8000u;
}

// How many snapshot seqs follow `older` up to and including `newer` (newer is seq_newer than
// older). 0xFFFF is never a snapshot's seq (SPEC.md §6.1), so a span across it holds one less.
constexpr uint16_t snapshot_seqs_between(uint16_t newer, uint16_t older) {
  const auto span = static_cast<uint16_t>(newer - older);
  const auto to_unused = static_cast<uint16_t>(0xFFFFu - older);  // 0xFFFF is older + this
  const bool crosses_unused = to_unused >= 1 && to_unused <= span;
  return crosses_unused ? static_cast<uint16_t>(span - 1) : span;
}

// Receiver side: the newest sequence received and a bitfield of the 32 before it (bit n set:
// ack - 1 - n received).
class AckState {
public:
  void received(uint16_t seq);
  [[nodiscard]] bool any() const { return any_; }
  [[nodiscard]] uint16_t ack() const { return ack_; }
  [[nodiscard]] uint32_t bits() const { return bits_; }

private:
  bool any_ = false;
  uint16_t ack_ = 0;
  uint32_t bits_ = 0;
};

// Sender side: is `seq` acknowledged by (ack, bits)?
constexpr bool acked_by(uint16_t seq, uint16_t ack, uint32_t bits) {
  if (seq == ack) return true;
  const auto back = static_cast<uint16_t>(ack - seq);
  return back >= 1 && back <= 32 && ((bits >> (back - 1)) & 1u) != 0;
}

// Replay window for 64-bit monotonically assigned packet numbers (IPsec-style, 256 wide):
// accepts a number once, rejects anything older than the window.
class ReplayWindow {
public:
  static constexpr uint64_t kWidth = 256;
  // True and remembered if `seq` is new; false for a replay or a too-old number.
  bool accept(uint64_t seq);
  [[nodiscard]] uint64_t highest() const { return highest_; }

private:
  bool any_ = false;
  uint64_t highest_ = 0;
  uint64_t bits_[kWidth / 64] = {};  // bit i: highest - i seen
};

// Smoothed round-trip time (RFC 6298: alpha 1/8, beta 1/4).
class RttEstimator {
public:
  void sample(double rtt_ms);
  [[nodiscard]] bool any() const { return any_; }
  [[nodiscard]] double srtt_ms() const { return srtt_; }
  [[nodiscard]] double rttvar_ms() const { return rttvar_; }

private:
  bool any_ = false;
  double srtt_ = 0, rttvar_ = 0;
};

}  // namespace throng::protocol
