#pragma once
// Deterministic, vectorisable replacements for libm in the hot loops. libm's expf is a call
// the auto-vectoriser cannot inline without -ffast-math (which the simulation forbids), and
// its result may differ between library versions. This one is plain IEEE arithmetic: the
// same bits in a SIMD lane and in scalar code, on every x86-64 machine.

#include <bit>
#include <cstdint>

namespace throng::sim {

// e^x, relative error < 2e-7 on [-87, 88] (Cephes expf: range reduction by ln 2 split in two
// parts, degree-5 minimax polynomial, scale by 2^n through the exponent bits).
inline float exp_approx(float x) {
  x = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
  // floor(t) through truncation, because GCC cannot vectorise a predicated floorf.
  const float t = x * 1.44269504088896341f + 0.5f;
  int32_t ni = static_cast<int32_t>(t);
  ni -= static_cast<float>(ni) > t ? 1 : 0;
  const float n = static_cast<float>(ni);
  float r = x - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  float y = 1.9875691500e-4f;
  y = y * r + 1.3981999507e-3f;
  y = y * r + 8.3334519073e-3f;
  y = y * r + 4.1665795894e-2f;
  y = y * r + 1.6666665459e-1f;
  y = y * r + 5.0000001201e-1f;
  y = y * (r * r) + r + 1.0f;
  const int32_t bits = (ni + 127) << 23;
  return y * std::bit_cast<float>(bits);
}

}  // namespace throng::sim
