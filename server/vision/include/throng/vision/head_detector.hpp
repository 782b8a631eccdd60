#pragma once
// The head-and-shoulders detector (seed 000 §3.1.2-3.1.3, stages 2-4): inside each foreground
// region, 32 x 32 windows of the canonical frame (head_window.hpp) are described by semantic
// LBP (slbp.hpp) and classified by a linear SVM; windows above threshold are thinned by
// non-maximum suppression on the floor and become the tracker's detections in place of blob
// centroids. So people walking together, one blob, come out as one detection per head, and
// regions with no head (bags, carts, shadows) come out as none.
//
// Perspective segments (seed 000, Figure 12): a model holds one linear SVM per range of view
// tilt (view_tilt_deg: the angle from the vertical at which the camera sees a person), because
// a person's look changes from a round head with shoulders under the camera to a leaning body
// at the edge of a wide lens. A region is classified by the segment of its own tilt.
//
// Model file (JSON, docs/vision.md): format "throng-head-detector", version, the feature layout
// (which must be exactly this build's: LBP(8,1), 58 S-LBP bins, 32-px window, 2x2 + 4x4
// regions, L1-sqrt, 1160 dims; another layout is refused, never misread), the canonical window,
// and per segment its tilt range, weights, bias and threshold. `content/tools/train-detector`
// makes it (head_training.hpp).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/blobs.hpp"
#include "throng/vision/calibration.hpp"
#include "throng/vision/error.hpp"
#include "throng/vision/head_window.hpp"
#include "throng/vision/slbp.hpp"
#include "throng/vision/tracks.hpp"

namespace throng::vision {

// Second stage of the cascade (seed 001): a histogram-intersection-kernel SVM,
// K(a, b) = sum_k min(a_k, b_k), on the windows the linear stage lets through. Its decision
// sum_i alpha_i K(sv_i, x) + bias is additive over dimensions, sum_k h_k(x_k) + bias with
// h_k(s) = sum_i alpha_i min(s, sv_ik) piecewise linear and concave in s (Maji, Berg and
// Malik, CVPR 2008), so it is kept as h_k sampled at kHikKnots points of [0, 1] (a descriptor's
// values lie there) and read by linear interpolation: 1160 look-ups a window, whatever the
// number of support vectors.
inline constexpr int kHikKnots = 17;
struct HikStage {
  std::vector<float> table;  // kSlbpDims x kHikKnots, dimension-major
  float bias = 0;
  float threshold = 0;  // a window passing the linear stage is a head when decision >= this
  [[nodiscard]] float decision(const float* descriptor) const;
};

struct HeadSegment {
  float max_tilt_deg = 90;  // people seen at tilts below this (and above the previous segment's)
  float bias = 0;           // linear decision value = weights . descriptor + bias
  // A window is a head when its linear decision is >= threshold (and, with a second stage,
  // its HIK decision >= hik->threshold: the linear threshold is then a gate set for recall).
  float threshold = 0;
  std::vector<float> weights;  // kSlbpDims
  std::optional<HikStage> hik;
};

struct HeadModel {
  HeadWindowParams window;
  std::vector<HeadSegment> segments;  // ascending max_tilt_deg; the last one covers the rest
  std::string provenance;             // how it was made (the trainer's command line and figures)

  // The segment for a view tilt (degrees).
  [[nodiscard]] const HeadSegment& segment_for(double tilt_deg) const;
  [[nodiscard]] size_t segment_index(double tilt_deg) const;
  // weights . descriptor + bias of one 1160-D descriptor.
  [[nodiscard]] static float decision(const HeadSegment& segment, const float* descriptor);
  // The cascade's verdict as a margin: >= 0 a head. The last stage's decision minus its
  // threshold; a window the linear gate stops gets its (negative) linear margin.
  [[nodiscard]] static float margin(const HeadSegment& segment, const float* descriptor);

  // Errors name the file: NotFound (missing), BadInput (not JSON, wrong format or version,
  // another feature layout, wrong weight count, non-finite values, unordered segments).
  static Result<HeadModel> load(const std::filesystem::path& file);
  static Result<HeadModel> parse(const std::string& json_text, const std::string& origin);
  [[nodiscard]] std::string to_json() const;
  [[nodiscard]] Status save(const std::filesystem::path& file) const;
};

// The shipped model: `content/models/head-slbp.json`, looked up from the working directory,
// then in the source tree this build came from.
std::filesystem::path default_head_model_path();

// Policy of the detector (VisionConfig section "heads"; the model holds what training decided).
struct HeadDetectorParams {
  int stride_px = 2;           // canonical pixels between windows: 1, 2, 4 or 8
  float threshold_offset = 0;  // added to every segment's threshold: > 0 fewer, surer heads
  float nms_m = 0.3f;          // heads closer on the floor than this are one head, (0, 2]
  // A window is only scored when at least this fraction of its central 16 x 16 is foreground:
  // a head is foreground, and most windows of a region's bounding box are not centred on it.
  float min_foreground = 0.35f;  // [0, 1]
  int min_region_px = 40;        // foreground regions smaller than this are not searched
  // The region's bounding box is grown by this fraction of the window's image size so that
  // windows can centre on heads at the region's edge.
  float roi_margin = 0.5f;  // [0, 2]
  // How windows become people. snap_m > 0 (the default): the region's blob detections
  // (blobs.hpp) are the people, each moved to the nearest head found within snap_m of it on
  // the floor: the heads give the position, the area the count, and the image box stays the
  // blob's (the person's extent). A region in which no window came within headless_min_margin
  // of the threshold is dropped (reject_headless: a bag, a cart, a shadow).
  float snap_m = 0.35f;  // [0, 2]
  bool reject_headless = true;
  float headless_min_margin = -1.0f;
  // snap_m 0: the heads alone, and with cap_by_area at most as many per region as its area
  // says people (people_in_region), plus extra_per_region, the best-scoring first: windows on
  // a person's shoulders, arms or legs score high often enough that without the cap a person
  // would come out as several.
  bool cap_by_area = true;
  int extra_per_region = 0;  // [0, 8]
  // Coarse to fine: windows 2 strides apart first, then the neighbours of those within this
  // much of the threshold (decision units). < 0: every window at one stride.
  float coarse_slack = 0.6f;
};
[[nodiscard]] Status validate_head_params(const HeadDetectorParams& params);

class HeadDetector {
public:
  // blobs: the area model of one person, for cap_by_area (blobs.hpp).
  HeadDetector(HeadModel model, HeadDetectorParams params, BlobParams blobs = {});

  // Detections in one frame: `gray` CV_8UC1, `clean_mask` the cleaned foreground (0/255) of the
  // same size. Each detection's image_point is the head's centre, floor where the person
  // stands (the head's centre mapped at window.head_height_m), box the window in the image,
  // score in (0, 1).
  std::vector<Detection> detect(const cv::Mat& gray, const cv::Mat& clean_mask,
                                const Calibration& calib);

  // The decision value of the window at top_left (on the cells' lattice): the same as
  // HeadModel::decision on its slbp_descriptor (to float rounding), without building it.
  static float window_decision(const SlbpCells& cells, cv::Point top_left,
                               const HeadSegment& segment);
  // The window's 1160-D descriptor from cell histograms (for the second stage).
  static void window_descriptor(const SlbpCells& cells, cv::Point top_left, float* out);

  // Windows scored in the last detect() (for the speed figures).
  [[nodiscard]] int64_t windows_scored() const { return windows_; }
  [[nodiscard]] const HeadModel& model() const { return model_; }
  [[nodiscard]] const HeadDetectorParams& params() const { return params_; }
  [[nodiscard]] const BlobParams& blob_params() const { return blobs_; }

private:
  struct Candidate {
    cv::Point2f image;
    cv::Point2f floor;
    cv::Rect2f box;
    float margin;  // decision - threshold
  };
  // Windows of region `label` (of regions_) into region_candidates_.
  void search_region(const cv::Mat& gray, const Calibration& calib, const cv::Rect& bbox, int label,
                     cv::Point2f centroid, int max_heads);
  void snap_region(const std::vector<size_t>& blobs);  // indices into blob_detections_
  // A blob detection standing in for a head the classifier missed.
  static Candidate stand_in(const Detection& blob);
  // Greedy non-maximum suppression of `in` on the floor, best first, at most `limit` kept.
  void suppress(std::vector<Candidate>& in, size_t limit, std::vector<Candidate>& out) const;

  HeadModel model_;
  HeadDetectorParams params_;
  BlobParams blobs_;
  std::vector<Candidate> region_candidates_, kept_;
  std::vector<uint8_t> visited_;
  Regions regions_;
  std::vector<Detection> blob_detections_;
  std::vector<int> blob_region_;                      // label of each blob detection
  std::vector<std::vector<size_t>> blobs_of_region_;  // by label
  cv::Mat region_mask_;
  float best_margin_ = 0;  // of the region being searched, linear stage
  std::vector<float> descriptor_;
  cv::Mat canon_, canon_fg_, codes_;
  SlbpCells cells_;
  cv::Mat fg_integral_;
  std::vector<Candidate> candidates_;
  int64_t windows_ = 0;
};

}  // namespace throng::vision
