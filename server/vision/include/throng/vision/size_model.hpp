#pragma once
// The person-size model learnt from the footage itself, for a camera without a camera file.
//
// Over a flat floor, a standing person's feet and head are related by a planar homology whose
// vertex is the vertical vanishing point (the nadir's image for a camera looking down) and whose
// ratio depends on the person's height over the camera's (Criminisi, Reid & Zisserman 2000;
// Lv, Zhao & Nevatia 2006). The homology here is that of a pinhole camera with square pixels,
// its principal point at the image centre and no roll, at height H above the floor and tilted
// by t from looking straight down, with focal length f: three numbers. They are fitted to the
// ends of isolated upright people (elongated foreground regions), robustly (a truncated
// quadratic loss, coarse grid then local refinement), with the people's shoulder width as the
// prior that sets f where the homology alone cannot (a camera looking straight down sees the
// same feet-to-head streaks for every f at a given f / H).
//
// The fit gives a Calibration like a camera file's: an image -> floor homography in metres (the
// floor's origin under the camera, y away from it along the view), the camera's height and its
// nadir, from which the rest of the stage derives the expected head size, body length and
// footprint at every image position.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/error.hpp"

namespace throng::vision {

// The two ends of one elongated foreground region along its main axis (which is the head and
// which the feet is for the fit to decide) and its width across that axis, image pixels.
struct PersonObservation {
  cv::Point2f end_a, end_b;
  float width_px = 0;
};

struct SizeFitParams {
  double person_height_m = 1.7;    // (1, 2.5]: the mean height of the people seen
  double shoulder_width_m = 0.45;  // (0.2, 1]: the width seen across a person, at shoulder height
  double shoulder_height_m = 1.45;
  // How far a region's ends reach beyond the person's axis along the view: the feet (half a
  // foot and some of a stride) and the head (its radius).
  double feet_offset_m = 0.1;
  double head_radius_m = 0.05;
  std::optional<double> fov_deg;  // horizontal field of view, when known: fixes f
  int min_observations = 40;      // isolated people (one per region and frame) before a fit
  double max_tilt_deg = 70;
  // The fit holds when at least this share of observations are within `inlier_fraction` of
  // their body length of the prediction.
  double min_inlier_share = 0.18;
  double inlier_fraction = 0.25;
  // ... and the median angle between the people's streaks and the camera's is at most this: a
  // rolled camera's streaks all turn one way, which no upright camera explains.
  double max_median_angle_deg = 15;
};

struct SizeFit {
  Calibration calibration;
  double focal_px = 0;
  double tilt_deg = 0;
  double camera_height_m = 0;
  cv::Point2d nadir_px;  // where the floor point under the camera is imaged (may be off-image)
  int observations = 0;
  double inlier_share = 0;
  double median_error = 0;      // of |predicted - observed head| / body length, inliers and not
  double median_angle_deg = 0;  // between observed and predicted feet-to-head directions
};

// BadInput with the reason when the fit cannot be made or does not hold: too few observations,
// too few that agree with any upright camera (a rolled camera, a floor that is not flat, or
// regions that are not single people).
Result<SizeFit> fit_size_model(std::span<const PersonObservation> observations, cv::Size image,
                               const SizeFitParams& params = {});

// The size model's policy, section "size_model" of the vision config: the people it assumes and
// the camera the stage starts from when there is no camera file (kept when the footage never
// shows enough isolated people to fit one: a clip too short, a floor always crowded).
struct SizeModelParams {
  float person_height_m = 1.7f;    // (1, 2.5]
  float shoulder_width_m = 0.45f;  // (0.2, 1]
  float fov_deg = 0;               // horizontal field of view when known, (0, 170); 0 unknown
  int min_observations = 40;       // [10, 100000]
  // A fit holds when this share of the people agree with it, (0, 1] (SizeFitParams).
  float min_agreement = 0.18f;
  // The default camera: an upright pinhole this high, tilted this far from straight down, with
  // this horizontal field of view. A mast or ceiling camera looking obliquely at a floor.
  float default_camera_height_m = 6;  // > person_height_m, <= 200
  float default_tilt_deg = 30;        // [0, 80]
  float default_fov_deg = 60;         // (0, 170)
};
// BadInput naming the first field out of its range.
[[nodiscard]] Status validate_size_model_params(const SizeModelParams& params);
[[nodiscard]] SizeFitParams size_fit_params(const SizeModelParams& params);
// The configured default camera for an image of `image` pixels.
Result<Calibration> default_camera(const SizeModelParams& params, cv::Size image);

// The camera of a fit's parameters as a Calibration (also what tests build true cameras with).
Result<Calibration> upright_camera(double focal_px, double tilt_deg, double height_m,
                                   cv::Size image);

// Elongated regions of a cleaned foreground mask (0/255) that look like one upright person:
// area within [min_area_px, max_area_fraction of the image], main axis from `min_elongation`
// to `max_elongation` times the cross axis, not touching the image border. Appended to `out`.
struct ObservationParams {
  int min_area_px = 120;
  double max_area_fraction = 0.02;
  double min_elongation = 1.8;
  double max_elongation = 5.5;
  int border_px = 2;
};
void collect_person_observations(const cv::Mat& clean_mask, std::vector<PersonObservation>& out,
                                 const ObservationParams& params = {});

}  // namespace throng::vision
