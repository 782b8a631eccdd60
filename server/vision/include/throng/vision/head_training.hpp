#pragma once
// Training of the head-and-shoulders detector (head_detector.hpp) on generated patches
// (head_patches.hpp), one linear SVM per perspective segment, with iterative hard-negative
// mining as in seed 001 (ALGORITHMS.md §3):
//   L1 on the positives P and a random subset N1 of the negatives; L_n on P and N_n, the
//   negatives of a fresh pool that every earlier classifier L1..L_{n-1} scores as positive;
//   the final linear SVM on P and N1 u ... u N_n.
// Positives are also used mirrored left to right (the canonical frame's vertical axis is the
// person's, so a mirror image is another valid person). Each segment's threshold is chosen on
// a validation set of its own seed (the best F1), and the model is scored on a held-out set of
// yet another seed, so the figures are not those of the data it was fitted or tuned on.
// cv::ml::SVM (OpenCV 4.6, C-SVC, linear kernel); same config -> same model.

#include <cstdint>
#include <string>
#include <vector>

#include "throng/vision/error.hpp"
#include "throng/vision/head_detector.hpp"
#include "throng/vision/head_patches.hpp"

namespace throng::vision {

struct HeadTrainConfig {
  uint64_t seed = 1;
  // Segment edges, degrees of view tilt: segments [e0, e1), [e1, e2), ...
  std::vector<float> segment_edges_deg{0, 30, 70};
  int positives = 1500;          // per segment, before mirroring
  int initial_negatives = 3000;  // N1, per segment
  int pool_negatives = 3000;     // each mining round's fresh pool, per segment
  int max_hard_per_round = 3000;
  int rounds = 2;  // mining rounds after L1
  int validation_positives = 400, validation_negatives = 1200;
  int held_out_positives = 600, held_out_negatives = 1800;
  double c = 0.05;  // SVM soft-margin C
  // Windows from synthetic-camera footage (synthetic.hpp; clips of their own seeds, varied
  // camera height, lens, crowd, lights): positives at the true heads, negatives everywhere on
  // and around people but away from heads, as the detector meets them in a region. The
  // patch generator's people stand alone or in small groups; footage adds what a region of
  // several people walking together looks like, window by window. 0 clips: patches only.
  int footage_clips = 10;   // per set (training, each mining round); validation, held-out
  int footage_frames = 24;  // frames used per clip (one every footage_step)
  int footage_step = 12;
  int footage_negatives_per_frame = 60;
  // The cascade's second stage (head_detector.hpp, HikStage): trained on the positives and
  // the negatives the final linear stage lets through once its threshold is lowered to keep
  // gate_recall of the validation positives, from every negative set so far and a fresh pool;
  // kept only when it raises the validation F1.
  // Measured not to pay off on the shipped settings (docs/vision.md): off unless asked for.
  bool hik = false;
  double gate_recall = 0.99;
  int hik_max_positives = 3000, hik_max_negatives = 4000;
  double hik_c = 1.0;
  // The canonical frame; smoothing sigma 0.8 px before LBP (0 -> 0.8: held-out F1 of segment
  // 0 on patches 0.78 -> 0.82, docs/vision.md).
  HeadWindowParams window = [] {
    HeadWindowParams w;
    w.smooth_sigma_px = 0.8f;
    return w;
  }();
};

// Windows of synthetic footage as patches (above), for one segment's tilt range.
PatchSet footage_patches(const HeadTrainConfig& config, uint64_t seed, float min_tilt_deg,
                         float max_tilt_deg);

struct PatchScore {
  int tp = 0, fp = 0, fn = 0, tn = 0;
  [[nodiscard]] double precision() const { return tp + fp > 0 ? double(tp) / (tp + fp) : 0; }
  [[nodiscard]] double recall() const { return tp + fn > 0 ? double(tp) / (tp + fn) : 0; }
  [[nodiscard]] double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0;
  }
};

struct SegmentTrainReport {
  float min_tilt_deg = 0, max_tilt_deg = 0;
  int positives = 0;                     // mirrored included
  std::vector<int> negatives_per_round;  // |N1|, |N2|, ...
  float threshold = 0;
  bool hik = false;  // the second stage paid off and is in the model
  int hik_support_vectors = 0;
  PatchScore validation_linear;  // the linear stage alone, at its own best threshold
  PatchScore validation, held_out;
  std::vector<std::pair<std::string, PatchScore>> held_out_by_kind;  // negatives' kinds: fp/tn
  double seconds = 0;
};

struct HeadTrainReport {
  std::vector<SegmentTrainReport> segments;
  PatchScore held_out;  // all segments pooled
};

// The 1160-D descriptor of a kPatchSide patch's central window (prepared as the detector
// prepares its canonical image: prepare_canonical).
void patch_descriptor(const cv::Mat& patch, const HeadWindowParams& window, float* out);

// BadInput for a config out of range (counts < 1, edges not ascending in [0, 90]).
Result<HeadModel> train_head_model(const HeadTrainConfig& config, HeadTrainReport* report);

// A segment's decisions on patches: positives at or above threshold are hits.
PatchScore score_patches(const HeadSegment& segment, const HeadWindowParams& window,
                         const std::vector<cv::Mat>& positives,
                         const std::vector<cv::Mat>& negatives);

}  // namespace throng::vision
