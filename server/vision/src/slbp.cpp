#include "throng/vision/slbp.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include <opencv2/core.hpp>

namespace throng::vision {

namespace {

std::array<uint8_t, 256> make_table() {
  std::array<uint8_t, 256> t{};
  for (int code = 0; code < 256; ++code) {
    const auto c = static_cast<uint8_t>(code);
    const auto rotated = static_cast<uint8_t>((c >> 1) | (c << 7));
    const int transitions = std::popcount(static_cast<unsigned>(c ^ rotated));
    if (transitions > 2) {
      t[static_cast<size_t>(code)] = kSlbpNone;
      continue;
    }
    const int ones = std::popcount(static_cast<unsigned>(c));
    if (ones == 0) {
      t[static_cast<size_t>(code)] = 0;
    } else if (ones == 8) {
      t[static_cast<size_t>(code)] = kSlbpBins - 1;
    } else {
      // The arc starts at the one whose lower neighbour (bit s - 1, circularly) is zero.
      int start = 0;
      for (int s = 0; s < 8; ++s) {
        const bool here = (c >> s) & 1;
        const bool before = (c >> ((s + 7) % 8)) & 1;
        if (here && !before) start = s;
      }
      t[static_cast<size_t>(code)] = static_cast<uint8_t>(1 + 8 * (ones - 1) + start);
    }
  }
  return t;
}

}  // namespace

const std::array<uint8_t, 256>& slbp_table() {
  static const std::array<uint8_t, 256> table = make_table();
  return table;
}

void lbp_codes(const cv::Mat& gray, cv::Mat& codes) {
  CV_Assert(gray.type() == CV_8UC1);
  cv::Mat padded;
  cv::copyMakeBorder(gray, padded, 1, 1, 1, 1, cv::BORDER_REPLICATE);
  codes.create(gray.size(), CV_8UC1);
  for (int y = 0; y < gray.rows; ++y) {
    const uint8_t* up = padded.ptr<uint8_t>(y);
    const uint8_t* mid = padded.ptr<uint8_t>(y + 1);
    const uint8_t* down = padded.ptr<uint8_t>(y + 2);
    uint8_t* out = codes.ptr<uint8_t>(y);
    for (int x = 0; x < gray.cols; ++x) {
      const int c = mid[x + 1];
      // Bit order: right, up-right, up, up-left, left, down-left, down, down-right (p = 0..7,
      // anticlockwise from the right, image y pointing down).
      out[x] = static_cast<uint8_t>((mid[x + 2] >= c) | ((up[x + 2] >= c) << 1) |
                                    ((up[x + 1] >= c) << 2) | ((up[x] >= c) << 3) |
                                    ((mid[x] >= c) << 4) | ((down[x] >= c) << 5) |
                                    ((down[x + 1] >= c) << 6) | ((down[x + 2] >= c) << 7));
    }
  }
}

void SlbpIntegral::build(const cv::Mat& codes) {
  CV_Assert(codes.type() == CV_8UC1);
  size_ = codes.size();
  const size_t w1 = static_cast<size_t>(size_.width) + 1;
  sums_.assign((static_cast<size_t>(size_.height) + 1) * w1 * kSlbpBins, 0);
  const auto& table = slbp_table();
  std::array<int32_t, kSlbpBins> row{};
  for (int y = 0; y < size_.height; ++y) {
    row.fill(0);
    const uint8_t* c = codes.ptr<uint8_t>(y);
    const int32_t* above = &sums_[(static_cast<size_t>(y) * w1) * kSlbpBins];
    int32_t* here = &sums_[(static_cast<size_t>(y + 1) * w1) * kSlbpBins];
    for (int x = 0; x < size_.width; ++x) {
      const uint8_t bin = table[c[x]];
      if (bin != kSlbpNone) row[bin] += 1;
      const size_t at = (static_cast<size_t>(x) + 1) * kSlbpBins;
      for (int b = 0; b < kSlbpBins; ++b)
        here[at + b] = above[at + b] + row[static_cast<size_t>(b)];
    }
  }
}

void SlbpIntegral::histogram(const cv::Rect& rect, int32_t* out) const {
  const cv::Rect r = rect & cv::Rect(0, 0, size_.width, size_.height);
  for (int b = 0; b < kSlbpBins; ++b) out[b] = 0;
  if (r.area() <= 0) return;
  const size_t w1 = static_cast<size_t>(size_.width) + 1;
  auto at = [&](int x, int y) {
    return &sums_[(static_cast<size_t>(y) * w1 + static_cast<size_t>(x)) * kSlbpBins];
  };
  const int32_t* a = at(r.x, r.y);
  const int32_t* b = at(r.x + r.width, r.y);
  const int32_t* c = at(r.x, r.y + r.height);
  const int32_t* d = at(r.x + r.width, r.y + r.height);
  for (int k = 0; k < kSlbpBins; ++k) out[k] = d[k] - b[k] - c[k] + a[k];
}

void SlbpCells::build(const cv::Mat& codes, int stride) {
  CV_Assert(codes.type() == CV_8UC1 && stride >= 1 && kCell % stride == 0);
  codes_ = codes;
  stride_ = stride;
  const int lw = codes.cols >= kCell ? (codes.cols - kCell) / stride + 1 : 0;
  const int lh = codes.rows >= kCell ? (codes.rows - kCell) / stride + 1 : 0;
  lattice_w_ = lw;
  const size_t cells = static_cast<size_t>(lw) * static_cast<size_t>(lh);
  if (bins_.size() < cells * kSlbpBins) bins_.resize(cells * kSlbpBins);
  done_.assign(cells, 0);
}

const uint8_t* SlbpCells::cell(int x, int y) const {
  CV_DbgAssert(x % stride_ == 0 && y % stride_ == 0 && x >= 0 && y >= 0 &&
               x + kCell <= codes_.cols && y + kCell <= codes_.rows);
  const size_t at = static_cast<size_t>(y / stride_) * static_cast<size_t>(lattice_w_) +
                    static_cast<size_t>(x / stride_);
  uint8_t* h = &bins_[at * kSlbpBins];
  if (done_[at]) return h;
  done_[at] = 1;
  std::fill(h, h + kSlbpBins, uint8_t{0});
  const auto& table = slbp_table();
  for (int r = 0; r < kCell; ++r) {
    const uint8_t* c = codes_.ptr<uint8_t>(y + r) + x;
    for (int k = 0; k < kCell; ++k) {
      const uint8_t bin = table[c[k]];
      if (bin != kSlbpNone) ++h[bin];  // at most 64 per bin
    }
  }
  return h;
}

void slbp_descriptor(const SlbpIntegral& integral, cv::Point top_left, float* out, float e) {
  std::array<int32_t, kSlbpBins> h{};
  int region = 0;
  for (int grid : {2, 4}) {
    const int side = kSlbpWindow / grid;
    for (int gy = 0; gy < grid; ++gy) {
      for (int gx = 0; gx < grid; ++gx, ++region) {
        integral.histogram(cv::Rect(top_left.x + gx * side, top_left.y + gy * side, side, side),
                           h.data());
        double l1 = 0;
        for (int32_t v : h) l1 += v;
        float* f = out + region * kSlbpBins;
        // Seed eq. 6: f = sqrt(v / (|v|_1 + e)).
        for (int k = 0; k < kSlbpBins; ++k)
          f[k] = static_cast<float>(std::sqrt(h[static_cast<size_t>(k)] / (l1 + e)));
      }
    }
  }
}

}  // namespace throng::vision
