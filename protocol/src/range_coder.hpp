#pragma once
// Adaptive binary range coder in the LZMA style (Igor Pavlov, LZMA SDK: LzmaEnc.c RangeEnc_*,
// LzmaDec.c): 32-bit range, 64-bit low with a cache byte and carry propagation, and direct
// (bypass) bits at probability 1/2. SPEC.md §5.6 describes it exactly.
//
// Departures from LZMA: probabilities have 15 bits instead of 11 and adapt at a rate that
// slows with the bits seen (Prob) instead of a fixed shift of 5; the encoder drops the first
// output byte (always 0, so the decoder starts with 4 bytes instead of 5); and the encoder can
// roll back to a mark (the snapshot encoder codes an agent, and undoes it when the part would
// overflow).
//
// The decoder is total: reading past the end yields zero bytes and sets overrun(); a part is
// well formed only if the decoder ends having read exactly every byte with a zero code value
// (the encoder's flush writes the final low, so the decoder's code is then 0).

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace throng::protocol::rc {

inline constexpr int kProbBits = 15;
inline constexpr uint32_t kProbOne = 1u << kProbBits;  // probabilities of a 0 bit, in 1/32768
inline constexpr uint16_t kProbHalf = kProbOne / 2;
inline constexpr uint32_t kTop = 1u << 24;

// An adaptive probability and how many bits it has seen (saturating at kMaxCount). It moves by
// 1/2^s of the distance to the bit just coded, s = ⌊log2(n + 2)⌋ (1 … kMaxShift): close to
// Laplace's rule of succession (n0 + 1) / (n + 2) while the model is fresh, so a part's models
// learn in a few bits, then an exponential window of about 2^kMaxShift bits (LZMA's fixed
// shift 5 learns slowly and, on 11 bits, cannot go below 1/64 for rare events).
inline constexpr int kMaxShift = 6;
inline constexpr uint8_t kMaxCount = (1u << kMaxShift) - 2;
struct Prob {
  uint16_t p = kProbHalf;  // probability of a 0 bit, in 1/kProbOne
  uint8_t n = 0;           // bits seen, up to kMaxCount
};
inline void adapt(Prob& p, uint32_t b) {
  const int s = std::bit_width(static_cast<unsigned>(p.n) + 2u) - 1;
  const uint32_t up = p.p + ((kProbOne - p.p) >> s), down = p.p - (p.p >> s);
  p.p = static_cast<uint16_t>(b == 0 ? up : down);
  p.n = static_cast<uint8_t>(p.n + (p.n < kMaxCount ? 1 : 0));
}

class Encoder {
public:
  void bit(Prob& p, uint32_t b) {
    journal_.emplace_back(&p, p);
    const uint32_t bound = (range_ >> kProbBits) * p.p;
    // Branch-free: the bits are unpredictable by design (they carry the information).
    const uint32_t one = 0u - (b & 1u);
    low_ += bound & one;
    range_ = (bound & ~one) | ((range_ - bound) & one);
    adapt(p, b);
    normalize();
  }

  // The low `n` bits of `v`, most significant first, each at probability 1/2.
  void direct(uint32_t v, int n) {
    for (int i = n - 1; i >= 0; --i) {
      range_ >>= 1;
      if (((v >> i) & 1u) != 0) low_ += range_;
      normalize();
    }
  }

  // Bytes the body would have if a 0 bit were coded with `p` and then finish() called.
  [[nodiscard]] size_t size_if_finished_after_zero(const Prob& p) const {
    uint32_t r = (range_ >> kProbBits) * p.p;
    size_t n = 0;
    for (; r < kTop; r <<= 8) ++n;
    return shifts_ + n + 4;
  }

  std::vector<uint8_t> finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    return std::move(out_);
  }

  struct Mark {
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
    size_t shifts, out_size;
    bool skip_first;
  };
  // Starts a new undo point (forgetting the previous one).
  Mark mark() {
    journal_.clear();
    return {low_, range_, cache_, cache_size_, shifts_, out_.size(), skip_first_};
  }
  // Restores the coder and every probability it changed since `m`.
  void rollback(const Mark& m) {
    for (size_t i = journal_.size(); i-- > 0;) *journal_[i].first = journal_[i].second;
    journal_.clear();
    low_ = m.low;
    range_ = m.range;
    cache_ = m.cache;
    cache_size_ = m.cache_size;
    shifts_ = m.shifts;
    out_.resize(m.out_size);
    skip_first_ = m.skip_first;
  }

private:
  void normalize() {
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }

  // LzmaEnc.c RangeEnc_ShiftLow: a byte leaves low; 0xFF bytes wait in the cache until it is
  // known whether a carry will ripple through them.
  void shift_low() {
    ++shifts_;
    if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const auto carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t temp = cache_;
      do {
        if (skip_first_) {
          skip_first_ = false;  // always 0: the interval never carries past the first byte
        } else {
          out_.push_back(static_cast<uint8_t>(temp + carry));
        }
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<uint8_t>(static_cast<uint32_t>(low_) >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  size_t shifts_ = 0;
  bool skip_first_ = true;
  std::vector<uint8_t> out_;
  std::vector<std::pair<Prob*, Prob>> journal_;
};

class Decoder {
public:
  explicit Decoder(std::span<const uint8_t> in) : in_(in) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next();
  }

  uint32_t bit(Prob& p) {
    const uint32_t bound = (range_ >> kProbBits) * p.p;
    // Branch-free, as the encoder.
    const uint32_t b = code_ >= bound ? 1u : 0u;
    const uint32_t one = 0u - b;
    code_ -= bound & one;
    range_ = (bound & ~one) | ((range_ - bound) & one);
    adapt(p, b);
    normalize();
    return b;
  }

  uint32_t direct(int n) {
    uint32_t v = 0;
    for (int i = 0; i < n; ++i) {
      range_ >>= 1;
      uint32_t b = 0;
      if (code_ >= range_) {
        code_ -= range_;
        b = 1;
      }
      v = (v << 1) | b;
      normalize();
    }
    return v;
  }

  [[nodiscard]] bool overrun() const { return overrun_; }
  // True when every byte was read, none past the end, and the code value came out exact.
  [[nodiscard]] bool ended_cleanly() const { return !overrun_ && pos_ == in_.size() && code_ == 0; }

private:
  void normalize() {
    while (range_ < kTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
  }
  uint32_t next() {
    if (pos_ < in_.size()) return in_[pos_++];
    overrun_ = true;
    return 0;
  }

  std::span<const uint8_t> in_;
  size_t pos_ = 0;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  bool overrun_ = false;
};

}  // namespace throng::protocol::rc
