#include "throng/vision/head_cnn.hpp"

#include <algorithm>
#include <cmath>
#include <system_error>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "throng/paths/content_dir.hpp"

namespace throng::vision {

namespace {

constexpr int kStride = 4;        // output cell, input pixels
constexpr int kPadMultiple = 16;  // the network's total stride

bool in_range(float v, float lo, float hi) {
  return v >= lo && v <= hi;
}

// Sub-cell offset of a peak along one axis: the vertex of the parabola through (-1, a),
// (0, b), (1, c), when b is a strict maximum.
float parabola_offset(float a, float b, float c) {
  const float den = a - 2 * b + c;
  return den < 0 ? std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f) : 0.f;
}

// Share of foreground pixels in the box, 0 when there is no mask.
double foreground_share(const cv::Mat& mask, cv::Rect box) {
  if (mask.empty()) return 1.0;
  box &= cv::Rect(0, 0, mask.cols, mask.rows);
  if (box.area() <= 0) return 0.0;
  return static_cast<double>(cv::countNonZero(mask(box))) / box.area();
}

}  // namespace

Status validate_head_cnn_params(const HeadCnnParams& p) {
  if (!(p.threshold > 0 && p.threshold < 1))
    return Error{ErrorCode::BadInput, fmt::format("threshold {} not in (0, 1)", p.threshold)};
  if (!in_range(p.background_threshold, p.threshold, 1)) {
    return Error{ErrorCode::BadInput,
                 fmt::format("background_threshold {} not in [threshold {}, 1]",
                             p.background_threshold, p.threshold)};
  }
  if (!in_range(p.target_head_px, 3, 40))
    return Error{ErrorCode::BadInput,
                 fmt::format("target_head_px {} not in [3, 40]", p.target_head_px)};
  if (!(p.max_scale > 0 && p.max_scale <= 2))
    return Error{ErrorCode::BadInput, fmt::format("max_scale {} not in (0, 2]", p.max_scale)};
  if (p.max_input_pixels < 4096)
    return Error{ErrorCode::BadInput,
                 fmt::format("max_input_pixels {} under 4096", p.max_input_pixels)};
  if (!in_range(p.nms_fraction, 0, 3))
    return Error{ErrorCode::BadInput, fmt::format("nms_fraction {} not in [0, 3]", p.nms_fraction)};
  if (!(p.head_diameter_m > 0 && p.head_diameter_m <= 1))
    return Error{ErrorCode::BadInput,
                 fmt::format("head_diameter_m {} not in (0, 1]", p.head_diameter_m)};
  if (!(p.head_height_m > 0 && p.head_height_m < 3))
    return Error{ErrorCode::BadInput,
                 fmt::format("head_height_m {} not in (0, 3)", p.head_height_m)};
  return Ok{};
}

std::filesystem::path default_head_cnn_path() {
  return throng::paths::shipped_file(std::filesystem::path("content") / "models" / "head-cnn.onnx");
}

cv::Mat head_cnn_input(const cv::Mat& bgr) {
  const int ph = (bgr.rows + kPadMultiple - 1) / kPadMultiple * kPadMultiple;
  const int pw = (bgr.cols + kPadMultiple - 1) / kPadMultiple * kPadMultiple;
  cv::Mat padded;
  cv::copyMakeBorder(bgr, padded, 0, ph - bgr.rows, 0, pw - bgr.cols, cv::BORDER_REPLICATE);
  return cv::dnn::blobFromImage(padded, 1.0 / 255.0, cv::Size(), cv::Scalar::all(127.5), false,
                                false, CV_32F);
}

HeadCnn::HeadCnn(cv::dnn::Net net, HeadCnnParams params, std::filesystem::path file)
    : net_(std::move(net)), params_(params), file_(std::move(file)) {}

Result<HeadCnn> HeadCnn::load(const std::filesystem::path& file, HeadCnnParams params) {
  if (Status ok = validate_head_cnn_params(params); !ok) return ok.error();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    return Error{ErrorCode::NotFound, fmt::format("head network {}: no such file", file.string())};
  }
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(file.string());
  } catch (const cv::Exception& e) {
    return Error{
        ErrorCode::BadInput,
        fmt::format("head network {}: not a network OpenCV can read: {}", file.string(), e.msg)};
  }
  if (net.empty()) {
    return Error{ErrorCode::BadInput,
                 fmt::format("head network {}: not a network OpenCV can read", file.string())};
  }
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  HeadCnn cnn(std::move(net), params, file);
  // A network of another shape would be misread, not refused, at the first frame.
  cv::Mat out;
  try {
    out = cnn.forward(head_cnn_input(cv::Mat(64, 96, CV_8UC3, cv::Scalar::all(128))));
  } catch (const cv::Exception& e) {
    return Error{
        ErrorCode::BadInput,
        fmt::format("head network {}: does not run on a 96x64 image: {}", file.string(), e.msg)};
  }
  if (out.dims != 4 || out.size[0] != 1 || out.size[1] != 2 || out.size[2] != 64 / kStride ||
      out.size[3] != 96 / kStride) {
    return Error{ErrorCode::BadInput,
                 fmt::format("head network {}: its output is not 1 x 2 x H/4 x W/4 (a heat map "
                             "and a size)",
                             file.string())};
  }
  return cnn;
}

cv::Mat HeadCnn::forward(const cv::Mat& blob) {
  net_.setInput(blob);
  return net_.forward();
}

double HeadCnn::scale_for(cv::Size size, const Calibration& calib, bool camera_known) const {
  double scale = params_.max_scale;
  if (camera_known && calib.geometry().height_m > 0) {
    const cv::Point2f centre(0.5f * static_cast<float>(size.width - 1),
                             0.5f * static_cast<float>(size.height - 1));
    const cv::Point2f floor = calib.image_to_floor(centre, params_.head_height_m);
    const double head_px =
        calib.pixels_per_metre(floor, params_.head_height_m) * params_.head_diameter_m;
    if (std::isfinite(head_px) && head_px > 0)
      scale = std::min(scale, params_.target_head_px / head_px);
  }
  const double pixels = static_cast<double>(size.width) * size.height;
  scale = std::min(scale, std::sqrt(params_.max_input_pixels / pixels));
  // Below a tenth the frame's people are a pixel or two: not a scale the network knows.
  return std::max(scale, 0.1);
}

std::vector<Detection> HeadCnn::detect(const cv::Mat& bgr, const cv::Mat& clean_mask,
                                       const Calibration& calib, bool camera_known) {
  const double scale = scale_for(bgr.size(), calib, camera_known);
  const cv::Size input(std::max(1, static_cast<int>(std::lround(bgr.cols * scale))),
                       std::max(1, static_cast<int>(std::lround(bgr.rows * scale))));
  const cv::Mat* frame = &bgr;
  if (input != bgr.size()) {
    cv::resize(bgr, resized_, input, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    frame = &resized_;
  }
  blob_ = head_cnn_input(*frame);
  last_input_ = cv::Size(blob_.size[3], blob_.size[2]);
  const cv::Mat out = forward(blob_);
  const int rows = out.size[2], cols = out.size[3];
  const cv::Mat heat(rows, cols, CV_32F, const_cast<float*>(out.ptr<float>(0, 0)));
  const cv::Mat size_map(rows, cols, CV_32F, const_cast<float*>(out.ptr<float>(0, 1)));
  cv::Mat pooled;
  cv::dilate(heat, pooled, cv::Mat::ones(3, 3, CV_8U));

  const double sx = static_cast<double>(input.width) / bgr.cols;
  const double sy = static_cast<double>(input.height) / bgr.rows;
  struct Peak {
    cv::Point2f image;
    float diameter_px;  // in the frame
    float score;
  };
  std::vector<Peak> peaks;
  for (int y = 0; y < rows; ++y) {
    const float* h = heat.ptr<float>(y);
    const float* p = pooled.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      // Written so that a NaN (a damaged network) is never a peak.
      if (!(h[x] >= params_.threshold) || h[x] < p[x]) continue;
      const float dx = x > 0 && x < cols - 1 ? parabola_offset(h[x - 1], h[x], h[x + 1]) : 0.f;
      const float dy = y > 0 && y < rows - 1 ? parabola_offset(heat.at<float>(y - 1, x), h[x],
                                                               heat.at<float>(y + 1, x))
                                             : 0.f;
      const double ix = (x + static_cast<double>(dx)) * kStride + 0.5 * (kStride - 1);
      const double iy = (y + static_cast<double>(dy)) * kStride + 0.5 * (kStride - 1);
      if (ix >= input.width || iy >= input.height) continue;  // on the padding
      const float log_size = size_map.at<float>(y, x);
      const double diameter =
          std::exp2(std::isfinite(log_size) ? std::clamp(log_size, 1.f, 8.f) : 3.f);
      peaks.push_back({cv::Point2f(static_cast<float>(ix / sx), static_cast<float>(iy / sy)),
                       static_cast<float>(diameter / std::min(sx, sy)), h[x]});
    }
  }
  // Best first; a peak within nms_fraction of a kept one's head is the same head.
  std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
    return a.score != b.score ? a.score > b.score
                              : std::tie(a.image.y, a.image.x) < std::tie(b.image.y, b.image.x);
  });
  std::vector<Detection> out_detections;
  std::vector<Peak> kept;
  for (const Peak& peak : peaks) {
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const Peak& k) {
      return cv::norm(k.image - peak.image) <
             params_.nms_fraction * std::max(k.diameter_px, peak.diameter_px);
    });
    if (duplicate) continue;
    const float r = 0.5f * peak.diameter_px;
    const cv::Rect head_box(
        cv::Point(static_cast<int>(peak.image.x - r), static_cast<int>(peak.image.y - r)),
        cv::Size(static_cast<int>(2 * r) + 1, static_cast<int>(2 * r) + 1));
    if (peak.score < params_.background_threshold && foreground_share(clean_mask, head_box) == 0)
      continue;
    kept.push_back(peak);
    Detection d;
    d.image_point = peak.image;
    d.floor = calib.image_to_floor(peak.image, params_.head_height_m);
    d.score = peak.score;
    // The person from head to feet: the feet are below the head's floor point.
    const cv::Point2f feet = calib.floor_to_image(d.floor, 0);
    float x0 = peak.image.x - r, x1 = peak.image.x + r, y0 = peak.image.y - r,
          y1 = peak.image.y + r;
    if (std::isfinite(feet.x) && std::isfinite(feet.y) &&
        cv::norm(feet - peak.image) < 8 * peak.diameter_px) {
      x0 = std::min(x0, feet.x - r);
      x1 = std::max(x1, feet.x + r);
      y0 = std::min(y0, feet.y - r);
      y1 = std::max(y1, feet.y + r);
    }
    const cv::Rect2f image(0, 0, static_cast<float>(bgr.cols), static_cast<float>(bgr.rows));
    d.box = cv::Rect2f(x0, y0, x1 - x0, y1 - y0) & image;
    out_detections.push_back(d);
  }
  return out_detections;
}

}  // namespace throng::vision
