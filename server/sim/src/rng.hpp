#pragma once
// Seeded random numbers with a fixed algorithm (SplitMix64), so a world's random draws are
// the same bits on every platform and standard library (std:: distributions are not).
// Used only in the serial phases of a tick (spawning, goal choice), in a fixed order.

#include <cmath>
#include <cstdint>

namespace throng::sim {

class Rng {
public:
  explicit Rng(uint64_t seed = 1) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  float uniform(float lo, float hi) { return lo + static_cast<float>(uniform()) * (hi - lo); }
  uint32_t below(uint32_t n) { return static_cast<uint32_t>(uniform() * n); }
  // Standard normal by Box-Muller.
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

private:
  uint64_t state_;
};

}  // namespace throng::sim
