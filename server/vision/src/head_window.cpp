#include "throng/vision/head_window.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace throng::vision {

void prepare_canonical(cv::Mat& canonical, const HeadWindowParams& params) {
  if (params.smooth_sigma_px > 0)
    cv::GaussianBlur(canonical, canonical, cv::Size(0, 0), params.smooth_sigma_px, 0,
                     cv::BORDER_REPLICATE);
}

double view_tilt_deg(const Calibration& calib, cv::Point2f floor, const HeadWindowParams& params) {
  const CameraGeometry& g = calib.geometry();
  const double above = g.height_m - params.scale_height_m;
  if (!(g.height_m > 0) || !(above > 0)) return 0;
  const double r = std::hypot(floor.x - g.nadir.x, floor.y - g.nadir.y);
  return std::atan2(r, above) * 180.0 / M_PI;
}

cv::Matx23d canonical_transform(const Calibration& calib, cv::Point2f floor, cv::Point2f image_at,
                                cv::Point2f canonical_at, const HeadWindowParams& params) {
  double ppm = calib.pixels_per_metre(floor, params.scale_height_m);
  if (!(ppm > 0) || !std::isfinite(ppm)) ppm = 1;
  const double k = kSlbpWindow / (params.window_m * ppm);
  // Rotation taking the image axis u (feet -> head) to canonical up (0, -1).
  double c = 1, s = 0;
  const cv::Point2f feet = calib.floor_to_image(floor, 0);
  const cv::Point2f head = calib.floor_to_image(floor, params.body_height_m);
  const double ux = head.x - feet.x, uy = head.y - feet.y;
  const double len = std::hypot(ux, uy);
  if (std::isfinite(len) && len >= params.min_axis_px) {
    // R = [[c, -s], [s, c]] with R u = (0, -len): c ux - s uy = 0, s ux + c uy = -len.
    c = -uy / len;
    s = -ux / len;
  }
  const double a = k * c, b = -k * s, d = k * s, e = k * c;
  const double tx = canonical_at.x - (a * image_at.x + b * image_at.y);
  const double ty = canonical_at.y - (d * image_at.x + e * image_at.y);
  return {a, b, tx, d, e, ty};
}

}  // namespace throng::vision
