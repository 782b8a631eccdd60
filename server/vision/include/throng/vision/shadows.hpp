#pragma once
// Cast shadows out of the foreground. A shadow darkens the floor but keeps its colour and its
// texture, so a foreground pixel is taken for shadow when, against the background model's
// colour there:
//   brightness ratio  r = <x, v> / |v|^2 lies in [min_ratio, max_ratio]          (Horprasert,
//   chromaticity      |x - r v| / (r |v|) <= max_chroma                            Harwood &
//                                                                                  Davis 1999;
//                                                                                  Cucchiara et
//                                                                                  al. 2003)
//   texture kept      the gradients of the frame and of the background agree over a window
//                     (normalised correlation >= min_texture_corr), or both are flat there
//                     (Sanin, Sanderson & Lovell 2012: shadows keep the floor's edges, people
//                     bring their own).
// Shadow pixels are cleared from the mask before the regions are found.

#include <opencv2/core.hpp>

#include "throng/vision/error.hpp"

namespace throng::vision {

struct ShadowParams {
  // Off by default: on the synthetic camera it costs foreground F (0.933 -> 0.917, seed 11), as
  // flat grey clothes on a flat grey floor pass all three tests; on for sunlit floors.
  bool enabled = false;
  float min_ratio = 0.25f;         // (0, 1): darker than this is not a shadow (a dark coat)
  float max_ratio = 0.92f;         // (min_ratio, 1]: brighter than this is noise, not shadow
  float max_chroma = 0.18f;        // [0, 1]: colour distortion relative to the shadowed colour
  float min_texture_corr = 0.55f;  // [-1, 1]
  // Mean squared Sobel gradient (grey levels^2) under which a window is flat.
  float flat_gradient = 120.0f;
  int window_px = 7;  // odd, [3, 31]: side of the texture window
};

// BadInput naming the field (min_ratio above max_ratio, a window that is not odd, ...).
[[nodiscard]] Status validate_shadow_params(const ShadowParams& params);

class ShadowRemover {
public:
  explicit ShadowRemover(ShadowParams params) : params_(params) {}
  // Clears the shadow pixels of `fg_mask` (CV_8UC1, 255 foreground) for the BGR frame and the
  // background's BGR image (same size). `shadow_mask`, when given, receives them (255).
  // Returns how many pixels were cleared.
  int apply(const cv::Mat& frame, const cv::Mat& background, cv::Mat& fg_mask,
            cv::Mat* shadow_mask = nullptr);
  [[nodiscard]] const ShadowParams& params() const { return params_; }

private:
  ShadowParams params_;
  cv::Mat gray_, bg_gray_, gx_, gy_, bx_, by_, cross_, fg_energy_, bg_energy_;
};

}  // namespace throng::vision
