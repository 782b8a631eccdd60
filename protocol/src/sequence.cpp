// Acks, replay window and RTT (SPEC.md §6).

#include "throng/protocol/sequence.hpp"

#include <cmath>

namespace throng::protocol {

void AckState::received(uint16_t seq) {
  if (!any_) {
    any_ = true;
    ack_ = seq;
    bits_ = 0;
    return;
  }
  if (seq == ack_) return;
  if (seq_newer(seq, ack_)) {
    const auto shift = static_cast<uint16_t>(seq - ack_);  // 1 .. 0x7FFF
    // The old ack becomes bit shift-1; 64-bit so a shift of 32 is defined.
    const uint64_t moved =
        shift >= 33 ? 0 : ((static_cast<uint64_t>(bits_) << 1 | 1u) << (shift - 1));
    bits_ = static_cast<uint32_t>(moved);
    ack_ = seq;
    return;
  }
  const auto back = static_cast<uint16_t>(ack_ - seq);
  if (back >= 1 && back <= 32) bits_ |= 1u << (back - 1);
}

bool ReplayWindow::accept(uint64_t seq) {
  constexpr size_t kWords = kWidth / 64;
  if (!any_) {
    any_ = true;
    highest_ = seq;
    for (auto& w : bits_) w = 0;
    bits_[0] = 1;
    return true;
  }
  if (seq > highest_) {
    const uint64_t shift = seq - highest_;
    if (shift >= kWidth) {
      for (auto& w : bits_) w = 0;
    } else {
      // Bit i means highest - i: moving to a higher number shifts every bit up by `shift`.
      const auto words = static_cast<size_t>(shift / 64);
      const auto bits = static_cast<unsigned>(shift % 64);
      for (size_t i = kWords; i-- > 0;) {
        uint64_t v = 0;
        if (i >= words) {
          v = bits_[i - words] << bits;
          if (bits != 0 && i >= words + 1) v |= bits_[i - words - 1] >> (64 - bits);
        }
        bits_[i] = v;
      }
    }
    bits_[0] |= 1;
    highest_ = seq;
    return true;
  }
  const uint64_t back = highest_ - seq;
  if (back >= kWidth) return false;
  uint64_t& word = bits_[back / 64];
  const uint64_t mask = uint64_t{1} << (back % 64);
  if ((word & mask) != 0) return false;
  word |= mask;
  return true;
}

void RttEstimator::sample(double rtt_ms) {
  if (!std::isfinite(rtt_ms) || rtt_ms < 0) return;
  if (!any_) {
    any_ = true;
    srtt_ = rtt_ms;
    rttvar_ = rtt_ms / 2;
    return;
  }
  // RFC 6298 §2.3: RTTVAR first, with the old SRTT.
  rttvar_ = 0.75 * rttvar_ + 0.25 * std::fabs(srtt_ - rtt_ms);
  srtt_ = 0.875 * srtt_ + 0.125 * rtt_ms;
}

}  // namespace throng::protocol
