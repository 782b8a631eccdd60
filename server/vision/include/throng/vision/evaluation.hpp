#pragma once
// The evaluation behind `throng-eval`: runs the vision pipeline over a source and scores it
// against ground truth (the synthetic source's own, or a MOTChallenge file), and in
// foreground mode scores background models against the synthetic source's true masks. The
// codebook pipeline can be run side by side with OpenCV's MOG2 and KNN on the same frames.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "throng/vision/error.hpp"
#include "throng/vision/head_points.hpp"
#include "throng/vision/metrics.hpp"
#include "throng/vision/pipeline.hpp"

namespace throng::vision {

struct EvalOptions {
  std::string source;
  std::optional<std::filesystem::path> gt;      // MOTChallenge file; synthetic: not needed
  double gt_world_to_metres = 1.0;              // 0.001 for PETS 2009 (millimetres)
  std::optional<std::filesystem::path> camera;  // camera file; synthetic: its own camera
  VisionConfig config;
  int64_t frames = -1;           // < 0: the whole source
  std::optional<MatchBy> match;  // default: floor if both sides have it, else IoU
  double max_floor_distance_m = 0.3;
  double min_iou = 0.5;
  int64_t score_from = -1;  // first scored frame; < 0: after the codebook's training
  // Ground-truth people less visible than this (cut by the image edge) are "don't care": not
  // counted as missed, and a hypothesis on them is not a false positive.
  double min_visibility = 0.5;
  bool foreground = false;  // score masks against the synthetic truth
  bool compare = false;     // also run MOG2 and KNN (+ the same blobs and tracker)
  double recovery_f = 0.9;  // F-measure a mask must get back to after an illumination event
  int recovery_run = 5;     // ... for this many consecutive frames
  std::optional<std::filesystem::path> render_dir;  // annotated frames (PNG)
  std::optional<std::filesystem::path> video;       // annotated video
  std::optional<std::filesystem::path> tracks_out;  // confirmed tracks, MOTChallenge lines
  std::optional<std::filesystem::path> counts_csv;  // frame, detections, tracks, ground truth
  // Learn the background from the first `prime` frames (all of the source if shorter), then
  // start again at frame 0 and score every frame: a camera that ran before the clip began.
  int64_t prime = 0;
  std::optional<std::filesystem::path> gt_points;   // hand-labelled heads (head_points.hpp)
  double point_radius_fraction = 0.03;              // match radius, fraction of image width
  std::optional<std::filesystem::path> points_out;  // confirmed head points, frame,id,x,y
};

struct ForegroundScore {
  double fmeasure = 0;  // pooled over scored frames outside the 1 s after each event
  double precision = 0, recall = 0;
  double fmeasure_all = 0;   // pooled over every scored frame
  int recovery_frames = -1;  // worst event: frames until F >= recovery_f again (-1: never)
  std::vector<int> recovery_per_event;
  bool scored = false;
};

struct VariantResult {
  std::string name;      // "codebook", "mog2", "knn"
  MotSummary tracking;   // confirmed tracks vs ground truth
  MotSummary detection;  // detections vs ground truth (ids ignored)
  // capture, background, blobs (clean-up and detection: heads or blobs, appearance), heads (the
  // head detector alone, with detector "slbp"), tracking, total.
  std::map<std::string, double> stage_median_ms;
  double ms_median = 0, ms_p99 = 0;  // whole pipeline per frame (capture excluded)
  ForegroundScore fg;
};

struct EvalReport {
  std::string source;
  std::string detector;  // "slbp" or "blobs"
  int64_t frames = 0;
  int64_t scored_from = 0;
  MatchBy match = MatchBy::Floor;
  bool has_ground_truth = false;
  std::vector<int64_t> illumination_events;
  double capture_ms_median = 0;
  VariantResult main;
  std::vector<VariantResult> comparison;
  int64_t primed_frames = 0;         // frames the background learnt before frame 0
  std::optional<PointScore> points;  // with gt_points: the main variant's head points
  std::optional<SizeFit> size_fit;   // the size model learnt from the footage, if any
};

Result<EvalReport> evaluate(const EvalOptions& options);

// The JSON object `throng-eval --json` prints (keys in docs/vision.md).
std::string report_json(const EvalReport& report, bool foreground);
// A readable table of the same.
std::string report_text(const EvalReport& report, bool foreground);

}  // namespace throng::vision
