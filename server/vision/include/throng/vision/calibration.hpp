#pragma once
// Image <-> floor mapping for one camera: a homography from >= 4 point correspondences
// (cv::findHomography), an optional lens model applied to points (never to whole frames: the
// OpenCV fisheye model of seeds 001 and 003), and the camera's height above its nadir so that
// a point seen at a person's head height maps to where the person stands.
//
// Height correction (pinhole camera at height H above the floor point N, its nadir): a point at
// height h above floor point P images where the floor point N + (P - N) * H / (H - h) would, so
// P = N + (Q - N) * (H - h) / H for the floor point Q the homography gives.

#include <filesystem>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/error.hpp"

namespace throng::vision {

struct LensModel {
  // OpenCV fisheye (equidistant) model: K the camera matrix, D = (k1, k2, k3, k4).
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Vec4d D{0, 0, 0, 0};
};

struct CameraGeometry {
  double height_m = 0;  // camera above the floor; 0 = unknown (no height correction)
  cv::Point2d nadir;    // floor point under the camera, metres
};

class Calibration {
public:
  // image_to_floor maps undistorted image pixels to floor metres. Errors: singular or
  // degenerate matrix, non-finite entries, image size not positive.
  static Result<Calibration> from_homography(const cv::Matx33d& image_to_floor, cv::Size image_size,
                                             std::optional<LensModel> lens = std::nullopt,
                                             CameraGeometry geometry = {});
  // >= 4 correspondences, not collinear; RANSAC off below 8 points. `lens`, when given, is
  // applied to the image points first.
  static Result<Calibration> from_points(const std::vector<cv::Point2d>& image_points,
                                         const std::vector<cv::Point2d>& floor_points,
                                         cv::Size image_size,
                                         std::optional<LensModel> lens = std::nullopt,
                                         CameraGeometry geometry = {});

  // Camera file (JSON, docs/vision.md): image size, homography or point pairs, lens, geometry.
  static Result<Calibration> load(const std::filesystem::path& file);
  [[nodiscard]] Status save(const std::filesystem::path& file) const;

  // height_m: height above the floor of the point seen at `pixel` (0 = on the floor).
  [[nodiscard]] cv::Point2f image_to_floor(cv::Point2f pixel, float height_m = 0) const;
  [[nodiscard]] cv::Point2f floor_to_image(cv::Point2f floor, float height_m = 0) const;
  // Local image scale at a floor point (sqrt of the floor->image Jacobian's determinant):
  // what a 1 m x 1 m patch there covers, as pixels per metre; at height_m above the floor (a
  // horizontal patch that high; the floor's scale when the camera height is unknown).
  [[nodiscard]] double pixels_per_metre(cv::Point2f floor, float height_m = 0) const;

  // RMS distance in metres between floor_points and the mapped image_points (the fit's error).
  [[nodiscard]] double floor_rms_error(const std::vector<cv::Point2d>& image_points,
                                       const std::vector<cv::Point2d>& floor_points) const;

  [[nodiscard]] const cv::Matx33d& image_to_floor_matrix() const { return image_to_floor_; }
  [[nodiscard]] cv::Size image_size() const { return image_size_; }
  [[nodiscard]] const std::optional<LensModel>& lens() const { return lens_; }
  [[nodiscard]] const CameraGeometry& geometry() const { return geometry_; }

private:
  cv::Matx33d image_to_floor_ = cv::Matx33d::eye();
  cv::Matx33d floor_to_image_ = cv::Matx33d::eye();
  cv::Size image_size_;
  std::optional<LensModel> lens_;
  CameraGeometry geometry_;
};

}  // namespace throng::vision
