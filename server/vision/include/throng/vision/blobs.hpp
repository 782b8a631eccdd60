#pragma once
// Foreground regions -> person detections (seed 000 §3.1.2, ROI detection): morphological
// clean-up, connected components, an area filter by the area one person covers at that floor
// position, and a split of regions much larger than one person into k people (k-means on the
// region's pixel coordinates, deterministic).
//
// Expected area of one person whose blob centroid maps to floor point P (Calibration):
//   s   = pixels_per_metre(P) * H / (H - shoulder_height_m)   (head and shoulders are nearer
//         the camera than the floor; H = camera height, factor 1 when H is unknown)
//   A   = s^2 * (footprint_w * footprint_d + lean * footprint_w * body_height_m * r / H)
// where r = |P - nadir| (the farther from the nadir, the more of the body's side is seen;
// lean term 0 when H is unknown).
//
// Where the person stands. With the camera's height H and nadir N known, a person standing at
// floor distance d from N is imaged as a streak along the radial line from N's image: its near
// end is the near side of the feet (height 0, floor distance d - feet_offset) and its far end the
// far side of the head (height body_height, floor distance d + head_radius). Each end, mapped
// at its height, gives an estimate of d; their weighted mean (head_weight) evens out the error
// of an unknown body height (head end) against a walking stride's reach (feet end). The ends are
// robust percentiles of the pixels' radial positions; an end that lies on the image border (the
// person is partly out of view) is not used. Without H (or a person within radial_min_px of the
// nadir's image), the centroid is mapped at point_height_m.

#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/error.hpp"
#include "throng/vision/tracks.hpp"

namespace throng::vision {

struct BlobParams {
  int open_radius = 1;   // px, [0, 10]: opening removes specks and thin noise lines
  int close_radius = 2;  // px, [0, 10]: closing fills holes and joins a person's parts
  // Person seen from above, metres: shoulder width x chest depth ~0.45 x 0.3.
  float footprint_width_m = 0.45f;
  float footprint_depth_m = 0.30f;
  float body_height_m = 1.7f;       // for the lean term
  float shoulder_height_m = 1.45f;  // where the footprint is seen, for the perspective scale
  float lean = 0.5f;                // [0, 2]: weight of the side view away from the nadir
  // Height of the blob's centroid on the body, for image_to_floor: ~1.2 m (a blob from above
  // is mostly head and shoulders, with some of the side).
  float point_height_m = 1.2f;
  float head_radius_m = 0.1f;  // far side of the head beyond the body's axis
  // Near end of the feet to where the person stands: half a foot and some of a walking
  // stride. 0.2 measured best (0.15-0.3 tried) on the synthetic camera.
  float feet_offset_m = 0.2f;
  float border_px = 1.5f;  // an end this close to the image border is cut off
  // [0, 1]: weight of the head end. The feet end scatters with the stride, the head end with
  // body height; 0.5 measured best of 0.5 / 0.65 / 0.8 (synthetic camera, 3 seeds).
  float head_weight = 0.5f;
  float end_percentile = 0.02f;  // [0, 0.2]: the ends are this fraction in from the extremes
  float radial_min_px = 12;      // closer to the nadir's image than this: use the centroid
  // Area filter, fractions of the expected area A: below min_area_ratio a region is noise;
  // from split_ratio on it is split into k = max(2, round(area / A)) people, at most
  // max_split. 1.25 measured best of 1.25 / 1.4 / 1.55 / 1.7 (tracking MOTA 0.85 vs 0.79 mean
  // over 3 seeds): two people walking side by side overlap, so their blob is < 2 A.
  float min_area_ratio = 0.3f;
  float split_ratio = 1.25f;
  int max_split = 8;
  int min_area_px = 20;  // absolute floor under the area filter, pixels
};

// fg_mask: CV_8UC1, nonzero = foreground. An empty or wrongly typed mask gives no detections.
// score: in (0, 1], 1 when the region's (or split part's) area equals the expected area,
// falling as it departs from it.
std::vector<Detection> find_blobs(const cv::Mat& fg_mask, const Calibration& calib,
                                  const BlobParams& params);

// BadInput naming the first field out of its range.
[[nodiscard]] Status validate_blob_params(const BlobParams& params);

// The two halves of find_blobs, for callers that keep the cleaned mask (the pipeline shows
// and scores it): morphological clean-up into `out` (CV_8UC1 0/255; released for an empty or
// wrongly typed mask), then the regions of an already cleaned mask.
void clean_foreground(const cv::Mat& fg_mask, const BlobParams& params, cv::Mat& out);
std::vector<Detection> find_blobs_in_clean_mask(const cv::Mat& clean_mask, const Calibration& calib,
                                                const BlobParams& params);

// The connected components (8-connected) of a cleaned mask: what find_blobs_in_clean_mask
// splits, and what the head detector searches region by region, labelled once a frame.
struct Regions {
  cv::Mat labels;     // CV_32S, 0 background
  cv::Mat stats;      // cv::connectedComponentsWithStats
  cv::Mat centroids;  // CV_64F
  int count = 0;      // labels 1 .. count - 1 are regions
};
void label_regions(const cv::Mat& clean_mask, Regions& out);  // empty or wrong type: none
// find_blobs_in_clean_mask on regions already labelled; region_of (if given) gets each
// detection's region label.
std::vector<Detection> find_blobs_in_regions(const Regions& regions, const Calibration& calib,
                                             const BlobParams& params,
                                             std::vector<int>* region_of = nullptr);
// How many people a region of `ratio` times one person's expected area holds: 0 below
// min_area_ratio (noise), 1 below split_ratio, else round(ratio) within [2, max_split].
int people_in_region(double ratio, const BlobParams& params);

// The expected image area in pixels of one person whose blob centroid is at `floor` (above).
double expected_person_area_px(const Calibration& calib, cv::Point2f floor,
                               const BlobParams& params);

}  // namespace throng::vision
