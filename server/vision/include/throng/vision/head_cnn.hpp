#pragma once
// The learned head detector: a small fully convolutional network (content/tools/head_cnn)
// that maps a frame to a heat map of head centres and each head's size at a quarter of its
// input resolution, run on the CPU by OpenCV's DNN module. Heads are the heat map's local
// maxima (Zhou, Wang and Kraehenbuehl 2019, "Objects as Points", Sec. 3), refined to sub-cell
// by a parabola through each axis's neighbours.
//
// Scale: the network was trained on heads 4.5-20 px across. The frame is resized so that a
// head at the image centre is about target_head_px, as the camera (its file, or the size model
// learnt from the footage) says, never above max_scale and never over max_input_pixels; with no
// known camera, the pixel budget alone sets the scale. Input sides are padded (by repeating the
// last row and column) to a multiple of 16, the network's total stride.
//
// The background model is a prior, not a gate: a peak on a stable background region (no
// foreground within the head's box) is kept only at background_threshold, so a person the
// background model absorbed is still found, and a lit or projected floor does not make heads
// appear or vanish by itself.
//
// Model file: ONNX, input "image" N x 3 x H x W (BGR / 255 - 0.5), output N x 2 x H/4 x W/4
// (channel 0 the heat map in [0, 1], channel 1 log2 of the head's diameter in input pixels).
// `content/tools/train-head-cnn` makes the shipped one, content/models/head-cnn.onnx.

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/error.hpp"
#include "throng/vision/tracks.hpp"

namespace throng::vision {

// Policy of the detector (VisionConfig section "cnn").
struct HeadCnnParams {
  float threshold = 0.4f;             // a peak's heat to be a head, (0, 1)
  float background_threshold = 0.7f;  // ... where no foreground is near, [threshold, 1]
  float target_head_px = 9;           // a head's diameter at the network's input, [3, 40]
  float max_scale = 1;                // of the frame, (0, 2]
  int max_input_pixels = 640 * 368;   // the network's input never exceeds this, >= 4096
  // Peaks closer than this fraction of the larger of their two heads are one head: a large
  // head spans several cells.
  float nms_fraction = 0.7f;      // [0, 3]
  float head_diameter_m = 0.18f;  // seen from above (an equal-area disc), for the scale, (0, 1]
  float head_height_m = 1.6f;     // of a head's centre above the floor, (0, 3)
};
[[nodiscard]] Status validate_head_cnn_params(const HeadCnnParams& params);

// The shipped network, content/models/head-cnn.onnx, found as the S-LBP model is.
std::filesystem::path default_head_cnn_path();

class HeadCnn {
public:
  // NotFound for a missing file; BadInput naming the file for one OpenCV cannot read or
  // whose output is not the two-channel quarter-resolution map above.
  static Result<HeadCnn> load(const std::filesystem::path& file, HeadCnnParams params);

  // The heads in a BGR frame. `clean_mask` (0/255, the frame's size, or empty: no prior) is
  // the cleaned foreground; `camera_known` says whether `calib` comes from a camera file or a
  // fitted size model (else its geometry is a guess and is not used to choose the scale). Each
  // detection's image_point is the head's centre, floor where the person stands (the head
  // seen at head_height_m), box the person from head to feet, score the peak's heat.
  std::vector<Detection> detect(const cv::Mat& bgr, const cv::Mat& clean_mask,
                                const Calibration& calib, bool camera_known);

  // The network's raw output for an input blob (1 x 3 x H x W float): 1 x 2 x H/4 x W/4.
  cv::Mat forward(const cv::Mat& blob);

  // The frame scale detect() uses for a frame of `size` (for the speed figures and logs).
  [[nodiscard]] double scale_for(cv::Size size, const Calibration& calib, bool camera_known) const;
  // The input size (padded) of the last detect().
  [[nodiscard]] cv::Size last_input() const { return last_input_; }
  [[nodiscard]] const HeadCnnParams& params() const { return params_; }
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

private:
  HeadCnn(cv::dnn::Net net, HeadCnnParams params, std::filesystem::path file);
  cv::dnn::Net net_;
  HeadCnnParams params_;
  std::filesystem::path file_;
  cv::Size last_input_;
  cv::Mat resized_, padded_, blob_;
};

// The blob the network takes: BGR / 255 - 0.5, sides padded to a multiple of 16.
cv::Mat head_cnn_input(const cv::Mat& bgr);

}  // namespace throng::vision
