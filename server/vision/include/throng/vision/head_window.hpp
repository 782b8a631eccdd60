#pragma once
// The detection window of the head-and-shoulders detector, and the "canonical" image frame it
// is read in (seed 000 §3.1.2-3.1.3). Training (head_patches.hpp) and detection
// (head_detector.hpp) both map the camera image into this frame, so a model sees people the
// same way whatever the camera:
//   - scale: the 32-pixel window spans window_m metres at scale_height_m above the floor (the
//     shoulders), so a head is about the same number of pixels wherever it is in the view;
//   - rotation: the person's vertical axis, as the camera sees it at that floor point (the
//     image of (P, 0) -> (P, body_height_m)), points up the canonical frame (-y). Away from
//     the nadir of an overhead camera people lean outwards (seed 000, Figure 12); rotated so,
//     the lean always shows at the same side of the window and only its amount varies, which
//     is what the perspective segments (tilt, below) separate.
// Near the nadir (the axis shorter than min_axis_px) and without a known camera height, the
// rotation is none: people there are seen from straight above.

#include <opencv2/core.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/slbp.hpp"

namespace throng::vision {

struct HeadWindowParams {
  float window_m = 0.64f;       // the window's side, metres at scale_height_m
  float scale_height_m = 1.5f;  // where the window's scale is taken (shoulders)
  float head_height_m = 1.62f;  // the head's centre above the floor: detection -> floor point
  float body_height_m = 1.7f;   // for the vertical axis (rotation)
  float min_axis_px = 2.0f;     // shorter image axis than this: no rotation
  // Gaussian smoothing of the canonical image before its LBP codes, sigma in canonical pixels
  // (0: none). LBP compares single pixels, so sensor noise on dark, flat areas flips codes.
  float smooth_sigma_px = 0.0f;
};

// At most this sigma: a 40-px training patch's 4-px margin holds the kernel's reach (3 sigma)
// for its window's edge pixels, as the detector's larger canonical image does.
inline constexpr float kMaxSmoothSigmaPx = 1.0f;

// The canonical image as the descriptor sees it: smoothed in place by params.smooth_sigma_px.
void prepare_canonical(cv::Mat& canonical, const HeadWindowParams& params);

// Image -> canonical affine transform at floor point `floor`, such that image point `image_at`
// maps to canonical point `canonical_at`. Canonical pixels: kSlbpWindow per window_m.
cv::Matx23d canonical_transform(const Calibration& calib, cv::Point2f floor, cv::Point2f image_at,
                                cv::Point2f canonical_at, const HeadWindowParams& params);

// Angle between the camera's line of sight to the shoulders of a person standing at `floor` and
// the vertical, degrees: 0 under the camera, growing outwards. 0 without a known camera height.
// Perspective segments are ranges of this angle.
double view_tilt_deg(const Calibration& calib, cv::Point2f floor, const HeadWindowParams& params);

}  // namespace throng::vision
