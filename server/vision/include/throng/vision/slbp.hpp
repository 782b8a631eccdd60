#pragma once
// Semantic local binary patterns (seed 000 §3.1.2; ALGORITHMS.md §2): the features of the
// head-and-shoulders detector.
//
//   LBP(8,1) (Ojala et al. 2002, seed eqs. 4-5): bit p of a pixel's code is s(g_p - g_c) for
//   its 8 neighbours, p = 0 at the right going anticlockwise (right, up-right, up, up-left,
//   left, down-left, down, down-right), s(x) = 1 for x >= 0.
//   Uniform codes have at most two 0/1 transitions around the circle: 58 of 256. Their ones
//   form one arc; semantic LBP (Mu et al., CVPR 2008, the seed's "Huang 2008") names each by
//   the arc's length L and its direction. Bins: 0 = no ones (a dark-centred spot), 57 = all
//   ones (a bright spot or flat area), 1 + 8 (L - 1) + s for an arc of L = 1..7 ones starting
//   at bit s. Non-uniform codes (noise, corners of textures) are not counted (kSlbpNone):
//   the seed's descriptor has exactly 58 bins per region.
//
// Descriptor of a 32 x 32 window (seed §3.1.2, Figure 10): 2 x 2 regions of 16 x 16 and 4 x 4
// regions of 8 x 8, one 58-bin histogram each, each normalised with L1-sqrt
// f = sqrt(v / (|v|_1 + e)) (seed eq. 6), concatenated: 20 x 58 = 1160 values.
// Region histograms come from an integral histogram of the region of interest, so a window
// costs 20 x 58 x 4 look-ups whatever its position.

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace throng::vision {

inline constexpr int kSlbpBins = 58;
inline constexpr uint8_t kSlbpNone = 58;  // a non-uniform code: not counted
inline constexpr int kSlbpWindow = 32;
inline constexpr int kSlbpRegions = 2 * 2 + 4 * 4;
inline constexpr int kSlbpDims = kSlbpRegions * kSlbpBins;  // 1160

// code -> S-LBP bin (0..57) or kSlbpNone.
const std::array<uint8_t, 256>& slbp_table();

// LBP(8,1) codes of a CV_8UC1 image (border pixels use replicated neighbours), CV_8UC1.
void lbp_codes(const cv::Mat& gray, cv::Mat& codes);

// Integral histogram of S-LBP bins over an image of codes: count(bin, rect) in O(1).
class SlbpIntegral {
public:
  SlbpIntegral() = default;
  explicit SlbpIntegral(const cv::Mat& codes) { build(codes); }
  void build(const cv::Mat& codes);  // CV_8UC1 LBP codes

  [[nodiscard]] cv::Size size() const { return size_; }
  // Histogram of rect (clipped to the image) into out[0..57].
  void histogram(const cv::Rect& rect, int32_t* out) const;

private:
  cv::Size size_;
  std::vector<int32_t> sums_;  // (h + 1) x (w + 1) x 58, row-major, bins innermost
};

// S-LBP histograms of the 8 x 8 cells whose top-left corners lie on a lattice of `stride`
// pixels (a divisor of 8): the building blocks of the descriptor's regions (a 4 x 4 region is
// a cell, a 2 x 2 region four cells) for windows on that lattice. A cell is counted the first
// time it is asked for (64 look-ups, one byte per bin) and kept: a detector that scores only
// some windows of an image (those on the foreground, coarse to fine) pays only for the cells
// those windows use, where an integral histogram costs 58 sums for every pixel.
class SlbpCells {
public:
  static constexpr int kCell = kSlbpWindow / 4;  // 8
  // `codes` (CV_8UC1 LBP codes) must outlive the cells' use; no cell is counted yet.
  void build(const cv::Mat& codes, int stride);
  [[nodiscard]] int stride() const { return stride_; }
  // The cell at (x, y): x in [0, cols - 8], y in [0, rows - 8], multiples of stride.
  [[nodiscard]] const uint8_t* cell(int x, int y) const;

private:
  cv::Mat codes_;
  int stride_ = 1, lattice_w_ = 0;
  mutable std::vector<uint8_t> bins_;
  mutable std::vector<uint8_t> done_;
};

// The 1160-D descriptor of the 32 x 32 window at `top_left` (inside the integral's image).
// e: the L1-sqrt regulariser of seed eq. 6.
void slbp_descriptor(const SlbpIntegral& integral, cv::Point top_left, float* out, float e = 1e-6f);

}  // namespace throng::vision
