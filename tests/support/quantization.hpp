#pragma once
// The plaza's wire quantization (40 m x 30 m, 60 Hz) for codec-level client tests.

#include "throng/protocol/snapshot.hpp"

namespace throng::test {

inline protocol::Quantization plaza_quantization() {
  protocol::Quantization q;
  q.min_x = 0;
  q.min_y = 0;
  q.max_x = 40;
  q.max_y = 30;
  q.tick_rate = 60;
  return q;
}

}  // namespace throng::test
