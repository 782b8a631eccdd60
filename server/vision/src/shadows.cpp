#include "throng/vision/shadows.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace throng::vision {

Status validate_shadow_params(const ShadowParams& p) {
  auto bad = [](const char* what) { return Status(Error{ErrorCode::BadInput, what}); };
  if (!(p.min_ratio > 0 && p.min_ratio < 1)) return bad("min_ratio must be in (0, 1)");
  if (!(p.max_ratio <= 1)) return bad("max_ratio must be at most 1");
  if (!(p.min_ratio < p.max_ratio))
    return bad("min_ratio must be below max_ratio (the shadow band cannot hold)");
  if (!(p.max_chroma >= 0 && p.max_chroma <= 1)) return bad("max_chroma must be in [0, 1]");
  if (!(p.min_texture_corr >= -1 && p.min_texture_corr <= 1))
    return bad("min_texture_corr must be in [-1, 1]");
  if (!(p.flat_gradient >= 0 && p.flat_gradient <= 1e6))
    return bad("flat_gradient must be in [0, 1e6]");
  if (p.window_px < 3 || p.window_px > 31 || p.window_px % 2 == 0)
    return bad("window_px must be odd, in [3, 31]");
  return Ok{};
}

int ShadowRemover::apply(const cv::Mat& frame, const cv::Mat& background, cv::Mat& fg_mask,
                         cv::Mat* shadow_mask) {
  if (shadow_mask) shadow_mask->create(fg_mask.size(), CV_8UC1), shadow_mask->setTo(0);
  if (!params_.enabled || frame.empty() || background.size() != frame.size() ||
      fg_mask.size() != frame.size() || cv::countNonZero(fg_mask) == 0) {
    return 0;
  }
  // Texture: normalised correlation of the two images' gradients over a window.
  cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  cv::cvtColor(background, bg_gray_, cv::COLOR_BGR2GRAY);
  cv::Sobel(gray_, gx_, CV_32F, 1, 0, 3, 0.25);
  cv::Sobel(gray_, gy_, CV_32F, 0, 1, 3, 0.25);
  cv::Sobel(bg_gray_, bx_, CV_32F, 1, 0, 3, 0.25);
  cv::Sobel(bg_gray_, by_, CV_32F, 0, 1, 3, 0.25);
  const cv::Size win(params_.window_px, params_.window_px);
  cv::boxFilter(gx_.mul(bx_) + gy_.mul(by_), cross_, CV_32F, win);
  cv::boxFilter(gx_.mul(gx_) + gy_.mul(gy_), fg_energy_, CV_32F, win);
  cv::boxFilter(bx_.mul(bx_) + by_.mul(by_), bg_energy_, CV_32F, win);

  const float lo = params_.min_ratio, hi = params_.max_ratio;
  const float chroma2 = params_.max_chroma * params_.max_chroma;
  const float corr_min = params_.min_texture_corr, flat = params_.flat_gradient;
  int cleared = 0;
  for (int y = 0; y < frame.rows; ++y) {
    uint8_t* m = fg_mask.ptr<uint8_t>(y);
    const uint8_t* x = frame.ptr<uint8_t>(y);
    const uint8_t* v = background.ptr<uint8_t>(y);
    const float* c = cross_.ptr<float>(y);
    const float* ef = fg_energy_.ptr<float>(y);
    const float* eb = bg_energy_.ptr<float>(y);
    uint8_t* out = shadow_mask ? shadow_mask->ptr<uint8_t>(y) : nullptr;
    for (int i = 0; i < frame.cols; ++i) {
      if (m[i] == 0) continue;
      const float xb = x[3 * i], xg = x[3 * i + 1], xr = x[3 * i + 2];
      const float vb = v[3 * i], vg = v[3 * i + 1], vr = v[3 * i + 2];
      const float v2 = vb * vb + vg * vg + vr * vr;
      if (v2 < 1) continue;
      const float r = (xb * vb + xg * vg + xr * vr) / v2;
      if (r < lo || r > hi) continue;
      const float db = xb - r * vb, dg = xg - r * vg, dr = xr - r * vr;
      if (db * db + dg * dg + dr * dr > chroma2 * r * r * v2) continue;
      const bool both_flat = ef[i] < flat && eb[i] < flat;
      const float denom = std::sqrt(ef[i] * eb[i]);
      const bool kept = both_flat || (denom > 0 && c[i] >= corr_min * denom);
      if (!kept) continue;
      m[i] = 0;
      if (out) out[i] = 255;
      ++cleared;
    }
  }
  return cleared;
}

}  // namespace throng::vision
