#pragma once
// Integers on the range coder (SPEC.md §5.7): zig-zag for signed values, then an adaptive
// Exp-Golomb binarization (Teuhola 1978; the binarization H.264 CABAC uses for large residuals):
// a zero flag, the exponent k = ⌊log2 v⌋ in unary with one model per position, the top mantissa
// bit with one model per k, and the remaining k - 1 mantissa bits direct.

#include <array>
#include <bit>
#include <cstdint>

#include "range_coder.hpp"

namespace throng::protocol {

inline constexpr uint32_t zigzag(int32_t v) {
  return (static_cast<uint32_t>(v) << 1) ^ static_cast<uint32_t>(v >> 31);
}
inline constexpr int32_t unzigzag(uint32_t u) {
  return static_cast<int32_t>((u >> 1) ^ (0u - (u & 1u)));
}

// Models for one field: values 0 … 2^32 - 1.
struct ValueModel {
  static constexpr int kMaxExp = 31;  // k ≤ 31; the unary run stops there without a 0
  uint16_t zero = rc::kProbHalf;
  std::array<uint16_t, kMaxExp> exp;
  std::array<uint16_t, kMaxExp + 1> top;
  ValueModel() {
    exp.fill(rc::kProbHalf);
    top.fill(rc::kProbHalf);
  }
};

inline void encode_value(rc::Encoder& e, ValueModel& m, uint32_t v) {
  if (v == 0) {
    e.bit(m.zero, 0);
    return;
  }
  e.bit(m.zero, 1);
  const int k = std::bit_width(v) - 1;  // 0 … 31
  for (int i = 0; i < k; ++i) e.bit(m.exp[i], 1);
  if (k < ValueModel::kMaxExp) e.bit(m.exp[k], 0);
  if (k >= 1) e.bit(m.top[k], (v >> (k - 1)) & 1u);
  if (k >= 2) e.direct(v, k - 1);
}

inline uint32_t decode_value(rc::Decoder& d, ValueModel& m) {
  if (d.bit(m.zero) == 0) return 0;
  int k = 0;
  while (k < ValueModel::kMaxExp && d.bit(m.exp[k]) != 0) ++k;
  uint32_t v = 1u << k;
  if (k >= 1) v |= d.bit(m.top[k]) << (k - 1);
  if (k >= 2) v |= d.direct(k - 1);
  return v;
}

inline void encode_signed(rc::Encoder& e, ValueModel& m, int32_t v) {
  encode_value(e, m, zigzag(v));
}
inline int32_t decode_signed(rc::Decoder& d, ValueModel& m) {
  return unzigzag(decode_value(d, m));
}

}  // namespace throng::protocol
