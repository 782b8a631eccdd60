#pragma once
// What the fuzz targets and their corpus generator share: the quantization and the baseline
// the snapshot parts in the corpus were encoded against.

#include "throng/protocol/crypto.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::fuzz {

inline constexpr protocol::Quantization kQuant{0.0f, 0.0f, 120.0f, 90.0f, 60};
inline constexpr uint32_t kBaselineTick = 1000;
inline constexpr uint32_t kTargetTick = 1002;

// 64 agents with ids 10, 13, 16, …, deterministic states (a linear congruential sequence).
inline protocol::View fuzz_baseline() {
  protocol::View v;
  v.tick = kBaselineTick;
  uint32_t s = 12345;
  auto next = [&](uint32_t mod) {
    s = s * 1103515245u + 12345u;
    return (s >> 8) % mod;
  };
  for (uint32_t i = 0; i < 64; ++i) {
    protocol::AgentState a;
    a.id = 10 + 3 * i;
    a.x = static_cast<uint16_t>(next(12001));
    a.y = static_cast<uint16_t>(next(9001));
    a.vx = static_cast<int16_t>(static_cast<int32_t>(next(121)) - 60);
    a.vy = static_cast<int16_t>(static_cast<int32_t>(next(121)) - 60);
    a.heading = (a.vx != 0 || a.vy != 0) ? protocol::heading_of(a.vx, a.vy) : 0;
    a.kind = static_cast<uint8_t>(next(3));
    a.team = static_cast<uint8_t>(next(4));
    v.agents.push_back(a);
  }
  return v;
}

inline protocol::SessionKey fuzz_key() {
  protocol::SessionKey k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(0xA0 + i);
  return k;
}

}  // namespace throng::fuzz
