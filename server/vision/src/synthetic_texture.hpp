#pragma once
// The synthetic camera's procedural textures: a lattice hash, value noise and anti-aliased
// coverage, shared by the floor and the bodies. Not a public interface.

#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>

namespace throng::vision::synth {

inline uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A hash of a lattice point to [0, 1): the floor's texture.
inline double hash01(int64_t ix, int64_t iy, uint64_t salt) {
  uint64_t x = salt ^ (static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ULL) ^
               (static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4fULL);
  return static_cast<double>(splitmix64(x) >> 11) * 0x1.0p-53;
}

inline double smooth(double t) {
  return t * t * (3 - 2 * t);
}

// Value noise in [0, 1), one octave at unit lattice spacing.
inline double value_noise(double x, double y, uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = smooth(x - fx), ty = smooth(y - fy);
  const double a = hash01(ix, iy, salt), b = hash01(ix + 1, iy, salt);
  const double c = hash01(ix, iy + 1, salt), d = hash01(ix + 1, iy + 1, salt);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

inline cv::Vec3d lerp(const cv::Vec3d& a, const cv::Vec3d& b, double t) {
  return a + (b - a) * t;
}

inline double clamp01(double v) {
  return v < 0 ? 0 : (v > 1 ? 1 : v);
}

// Coverage of a line of width w (metres) at distance d from its centre, pixel size px metres.
inline double line_cover(double d, double w, double px) {
  return clamp01((w * 0.5 - std::abs(d)) / px + 0.5);
}

inline uint8_t to_u8(double v) {
  return static_cast<uint8_t>(v <= 0 ? 0 : (v >= 255 ? 255 : static_cast<int>(v + 0.5)));
}

}  // namespace throng::vision::synth
