#pragma once
// Integers on the range coder (SPEC.md §5.7): zig-zag for signed values, then an adaptive
// Exp-Golomb binarization (Teuhola 1978; the binarization H.264 CABAC uses for large residuals):
// a zero flag, the exponent k = ⌊log2 v⌋ in unary with one model per position, then the k
// mantissa bits below the leading one. Small values (k ≤ kTreeExp) code their mantissa with a
// binary tree of models (one per prefix, as LZMA's bit trees), so their whole distribution is
// learnt; larger ones model only the top mantissa bit and send the rest direct.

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

// Tree models for exponent k start at 2^k - k - 1 and number 2^k - 1.
constexpr size_t tree_offset(int k) {
  return (size_t{1} << k) - static_cast<size_t>(k) - 1;
}

// Models for one field: values 0 … 2^32 - 1.
struct ValueModel {
  static constexpr int kMaxExp = 31;  // k ≤ 31; the unary run stops there without a 0
  static constexpr int kTreeExp = 5;  // k = 1 … 5: mantissa by bit tree
  rc::Prob zero;
  std::array<rc::Prob, kMaxExp> exp;
  std::array<rc::Prob, kMaxExp + 1> top;  // k > kTreeExp
  std::array<rc::Prob, tree_offset(kTreeExp + 1)> tree;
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
  if (k == 0) return;
  if (k <= ValueModel::kTreeExp) {
    rc::Prob* t = &m.tree[tree_offset(k)];
    uint32_t node = 1;
    for (int i = k - 1; i >= 0; --i) {
      const uint32_t b = (v >> i) & 1u;
      e.bit(t[node - 1], b);
      node = (node << 1) | b;
    }
    return;
  }
  e.bit(m.top[k], (v >> (k - 1)) & 1u);
  e.direct(v, k - 1);
}

inline uint32_t decode_value(rc::Decoder& d, ValueModel& m) {
  if (d.bit(m.zero) == 0) return 0;
  int k = 0;
  while (k < ValueModel::kMaxExp && d.bit(m.exp[k]) != 0) ++k;
  if (k == 0) return 1;
  if (k <= ValueModel::kTreeExp) {
    rc::Prob* t = &m.tree[tree_offset(k)];
    uint32_t node = 1;
    for (int i = 0; i < k; ++i) node = (node << 1) | d.bit(t[node - 1]);
    return node;  // the leading 1 and the k mantissa bits
  }
  uint32_t v = 1u << k;
  v |= d.bit(m.top[k]) << (k - 1);
  v |= d.direct(k - 1);
  return v;
}

inline void encode_signed(rc::Encoder& e, ValueModel& m, int32_t v) {
  encode_value(e, m, zigzag(v));
}
inline int32_t decode_signed(rc::Decoder& d, ValueModel& m) {
  return unzigzag(decode_value(d, m));
}

}  // namespace throng::protocol
