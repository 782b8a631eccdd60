#pragma once
// Training patches of the head-and-shoulders detector (seed 000 §3.1.2-3.1.3), rendered with the
// synthetic camera's renderer (people, floors, shadows, objects) and read in the detector's
// canonical frame (head_window.hpp), so that a model trained on them sees people the way the
// detector maps any camera's image.
//
// A patch is kPatchSide x kPatchSide grey pixels (CV_8UC1); the 32 x 32 detection window
// (kSlbpWindow) sits at (kPatchMargin, kPatchMargin) - (kPatchMargin + 32, kPatchMargin + 32), so
// LBP codes at the window's border see real neighbours and training can jitter by a few pixels.
//
// Every sample has its own camera (straight down, 3-8 m high, a focal length giving shoulders of
// about 25-110 image pixels), floor, light, photometrics (gain, gradient, blur, sensor noise),
// drawn from its own random stream derived from (seed, kind of sample, index): a sample does not
// depend on how many others are made, and the same config gives bit-identical patches with the
// same build (compiler flags, libm, OpenCV) on any number of threads.
//
// Positives: one person (random build and looks, heading, gait phase), sometimes (p 0.35) with
// one or two neighbours 0.4-0.7 m away side by side or behind, the head's centre within
// jitter_px canonical pixels of the patch centre. Negatives: NegativeKind, in turn (index % 6).

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/head_window.hpp"
#include "throng/vision/slbp.hpp"

namespace throng::vision {

inline constexpr int kPatchMargin = 4;
inline constexpr int kPatchSide = kSlbpWindow + 2 * kPatchMargin;  // 40

enum class NegativeKind : uint8_t {
  Floor,          // floor textures, tile edges, painted lines and marks; nobody
  Shadow,         // people's shadows, the people themselves outside the window
  PartOfPerson,   // a person's body >= 0.45 window from the head: shoulder, torso, legs, bag
  BetweenPeople,  // the midpoint between two heads 0.4-0.7 m apart
  Object,         // bags, suitcases, boxes, chairs, trolleys, bins, plants, balls, helmets
  Dark,           // floor or objects with the lights off (gain 0.2-0.45) and noise
};
inline constexpr int kNegativeKinds = 6;
const char* negative_kind_name(NegativeKind k);  // "floor", "shadow", "part_of_person", ...

// Ranges (a value outside is clamped): positives, negatives >= 0; min_tilt_deg in [0, 75],
// max_tilt_deg in [min_tilt_deg + 0.5, 80]; jitter_px in [0, 8]; window.window_m in [0.2, 2],
// window.scale_height_m in [0.5, 2.2], window.head_height_m in [0.5, 2.2],
// window.body_height_m in [0.5, 2.5] (non-finite values: the defaults).
struct PatchSetConfig {
  uint64_t seed = 1;
  int positives = 1000;
  int negatives = 3000;
  // Perspective segment: people are placed so that view_tilt_deg() of their floor point is in
  // [min_tilt_deg, max_tilt_deg) (uniformly).
  float min_tilt_deg = 0, max_tilt_deg = 60;
  HeadWindowParams window;
  float jitter_px = 1.5f;  // positives: head centre within this many canonical px of the centre
};

PatchSetConfig clamp_patch_config(PatchSetConfig config);

struct PatchSet {
  std::vector<cv::Mat> positives;  // kPatchSide x kPatchSide CV_8UC1 each
  std::vector<cv::Mat> negatives;
  std::vector<NegativeKind> negative_kinds;  // parallel to negatives
  // view_tilt_deg of each patch's floor point (the calibration of its own camera).
  std::vector<float> positive_tilt_deg, negative_tilt_deg;
};

// One sample, as generate_patches makes it: the patch for index i of a set with this config
// does not depend on the counts, so callers may make samples in any order or on many threads.
struct PatchSample {
  cv::Mat patch;                            // kPatchSide x kPatchSide CV_8UC1
  NegativeKind kind = NegativeKind::Floor;  // negatives only
  float tilt_deg = 0;                       // view_tilt_deg at the sample's floor point
};
PatchSample generate_positive(const PatchSetConfig& config, int index);
PatchSample generate_negative(const PatchSetConfig& config, int index);

// Same config (seed included) -> bit-identical patches with the same build, on any thread count.
// Throws nothing but std::bad_alloc; a config out of range is clamped (clamp_patch_config).
PatchSet generate_patches(const PatchSetConfig& config);

// For debugging/docs: patches (CV_8UC1, any sizes; empty ones left blank) tiled `cols` per row
// (at least 1) on a black background, one pixel apart. Empty input: an empty image.
cv::Mat patch_mosaic(const std::vector<cv::Mat>& patches, int cols);

}  // namespace throng::vision
