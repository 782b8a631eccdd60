#include "throng/vision/size_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace throng::vision {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The upright pinhole camera of size_model.hpp. World: x right, y away from the camera along
// the view, z up; camera at (0, 0, H). Rotation rows: image x, image y (down), optical axis.
struct Camera {
  double f = 0, cx = 0, cy = 0, st = 0, ct = 1, h = 0;

  Camera(double focal, double tilt_deg, double height, cv::Size image)
      : f(focal),
        cx(0.5 * image.width),
        cy(0.5 * image.height),
        st(std::sin(tilt_deg * kDeg)),
        ct(std::cos(tilt_deg * kDeg)),
        h(height) {}

  // Camera coordinates of world point (x, y, z).
  [[nodiscard]] cv::Vec3d to_camera(double x, double y, double z) const {
    return {x, -y * ct - (z - h) * st, y * st - (z - h) * ct};
  }
  // The floor point imaged at `p`, or false when the ray does not meet the floor ahead.
  bool pixel_to_floor(cv::Point2d p, double* x, double* y) const {
    const double u = (p.x - cx) / f, v = (p.y - cy) / f;
    // Ray direction in world coordinates: R^T (u, v, 1).
    const double dx = u, dy = -v * ct + st, dz = -v * st - ct;
    if (dz >= -1e-9) return false;
    const double s = h / -dz;
    *x = s * dx;
    *y = s * dy;
    return true;
  }
  bool project(double x, double y, double z, cv::Point2d* p) const {
    const cv::Vec3d c = to_camera(x, y, z);
    if (c[2] <= 1e-6) return false;
    *p = {cx + f * c[0] / c[2], cy + f * c[1] / c[2]};
    return true;
  }
  [[nodiscard]] cv::Matx33d floor_to_image() const {
    // Columns: K times the rotation's first two columns and the translation -R C.
    const cv::Matx33d k(f, 0, cx, 0, f, cy, 0, 0, 1);
    const cv::Matx33d rt(1, 0, 0, 0, -ct, h * st, 0, st, h * ct);
    return k * rt;
  }
};

struct Residual {
  double head = 1e9;      // |predicted - observed head| / body length, best orientation
  double width = 1e9;     // |observed - predicted width| / predicted width
  double angle_deg = 90;  // between the observed and the predicted feet-to-head direction
  bool valid = false;
};

Residual residual(const Camera& cam, const PersonObservation& o, const SizeFitParams& p,
                  bool with_angle = false) {
  Residual best;
  // sqrt, not hypot: these are pixels and metres, nowhere near overflow, and this runs for
  // every camera the fit tries.
  const double lx = double{o.end_a.x} - o.end_b.x, ly = double{o.end_a.y} - o.end_b.y;
  const double length = std::max(4.0, std::sqrt(lx * lx + ly * ly));
  for (int flip = 0; flip < 2; ++flip) {
    const cv::Point2d feet = flip ? o.end_b : o.end_a;
    const cv::Point2d head = flip ? o.end_a : o.end_b;
    double x = 0, y = 0;
    cv::Point2d predicted;
    if (!cam.pixel_to_floor(feet, &x, &y)) continue;
    // A region's ends are not the person's axis: its near end is the near side of the feet,
    // its far end the far side of the head, both along the line from the camera's nadir.
    const double r = std::sqrt(x * x + y * y);
    const double ox = r > 1e-6 ? x / r : 0, oy = r > 1e-6 ? y / r : 0;
    x += ox * p.feet_offset_m;
    y += oy * p.feet_offset_m;
    if (!cam.project(x + ox * p.head_radius_m, y + oy * p.head_radius_m, p.person_height_m,
                     &predicted))
      continue;
    const double mx = predicted.x - head.x, my = predicted.y - head.y;
    const double miss = std::sqrt(mx * mx + my * my) / length;
    if (miss < best.head) {
      best.head = miss;
      const cv::Vec3d s = cam.to_camera(x, y, p.shoulder_height_m);
      const double w = cam.f * p.shoulder_width_m / s[2];
      best.width = std::abs(o.width_px - w) / std::max(w, 1.0);
      cv::Point2d axis_feet;  // where the person stands, on the image
      if (with_angle && cam.project(x, y, 0, &axis_feet)) {
        const cv::Point2d seen = head - feet, want = predicted - axis_feet;
        const double n = cv::norm(seen) * cv::norm(want);
        best.angle_deg =
            n > 1e-9 ? std::acos(std::clamp(seen.dot(want) / n, -1.0, 1.0)) / kDeg : 90.0;
      }
      best.valid = true;
    }
  }
  return best;
}

// Truncated quadratic: an observation that fits no camera (a pair, a bag, a shadow) costs the
// same however badly it misses.
double loss(const Camera& cam, std::span<const PersonObservation> obs, const SizeFitParams& p) {
  double sum = 0;
  for (const PersonObservation& o : obs) {
    const Residual r = residual(cam, o, p);
    const double head = std::min(r.head, 0.3), width = std::min(r.width, 0.5);
    sum += head * head + 0.3 * width * width;
  }
  return sum;
}

}  // namespace

Result<Calibration> upright_camera(double focal_px, double tilt_deg, double height_m,
                                   cv::Size image) {
  if (!(focal_px > 0) || !(height_m > 0) || !(tilt_deg >= 0 && tilt_deg < 89)) {
    return Error{ErrorCode::BadInput,
                 fmt::format("camera focal {} px, tilt {} deg, height {} m is not a camera",
                             focal_px, tilt_deg, height_m)};
  }
  const Camera cam(focal_px, tilt_deg, height_m, image);
  return Calibration::from_homography(cam.floor_to_image().inv(), image, std::nullopt,
                                      CameraGeometry{height_m, {0, 0}});
}

Status validate_size_model_params(const SizeModelParams& p) {
  const auto bad = [](const char* key, double v, const char* range) {
    return Error{ErrorCode::BadInput, fmt::format("{} {} is out of range {}", key, v, range)};
  };
  if (!(p.person_height_m > 1 && p.person_height_m <= 2.5))
    return bad("person_height_m", p.person_height_m, "(1, 2.5]");
  if (!(p.shoulder_width_m > 0.2 && p.shoulder_width_m <= 1))
    return bad("shoulder_width_m", p.shoulder_width_m, "(0.2, 1]");
  if (!(p.fov_deg == 0 || (p.fov_deg > 0 && p.fov_deg < 170)))
    return bad("fov_deg", p.fov_deg, "(0, 170) or 0 (unknown)");
  if (p.min_observations < 10 || p.min_observations > 100000)
    return bad("min_observations", p.min_observations, "[10, 100000]");
  if (!(p.min_agreement > 0 && p.min_agreement <= 1))
    return bad("min_agreement", p.min_agreement, "(0, 1]");
  if (!(p.default_camera_height_m > p.person_height_m && p.default_camera_height_m <= 200))
    return bad("default_camera_height_m", p.default_camera_height_m, "(person_height_m, 200]");
  if (!(p.default_tilt_deg >= 0 && p.default_tilt_deg <= 80))
    return bad("default_tilt_deg", p.default_tilt_deg, "[0, 80]");
  if (!(p.default_fov_deg > 0 && p.default_fov_deg < 170))
    return bad("default_fov_deg", p.default_fov_deg, "(0, 170)");
  return Ok{};
}

SizeFitParams size_fit_params(const SizeModelParams& p) {
  SizeFitParams f;
  f.person_height_m = p.person_height_m;
  f.shoulder_width_m = p.shoulder_width_m;
  if (p.fov_deg > 0) f.fov_deg = p.fov_deg;
  f.min_observations = p.min_observations;
  f.min_inlier_share = p.min_agreement;
  return f;
}

Result<Calibration> default_camera(const SizeModelParams& p, cv::Size image) {
  if (Status ok = validate_size_model_params(p); !ok) return ok.error();
  const double focal = 0.5 * image.width / std::tan(0.5 * p.default_fov_deg * kDeg);
  return upright_camera(focal, p.default_tilt_deg, p.default_camera_height_m, image);
}

Result<SizeFit> fit_size_model(std::span<const PersonObservation> observations, cv::Size image,
                               const SizeFitParams& p) {
  const int n = static_cast<int>(observations.size());
  if (n < p.min_observations) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{} isolated people seen, the size model needs at least {}", n,
                             p.min_observations)};
  }
  // The grid sees an even subsample; refinement sees every observation.
  std::vector<PersonObservation> sample;
  const int step = std::max(1, n / 200);
  for (int i = 0; i < n; i += step) sample.push_back(observations[static_cast<size_t>(i)]);

  const double half_w = 0.5 * image.width;
  const auto focal_of_fov = [&](double fov) { return half_w / std::tan(0.5 * fov * kDeg); };
  const double log_f_lo = std::log(focal_of_fov(150)), log_f_hi = std::log(focal_of_fov(15));
  const bool fixed_f = p.fov_deg.has_value();
  const double log_h_lo = std::log(p.person_height_m * 1.15), log_h_hi = std::log(80.0);

  double best = 1e300, bt = 0, blf = 0, blh = 0;
  const int tilt_steps = static_cast<int>(p.max_tilt_deg / 2.5) + 1;
  const int f_steps = fixed_f ? 1 : 28;
  const int h_steps = 30;
  // Keeps the camera (tilt, log focal, log height) if it explains `obs` better; true if kept.
  const auto try_camera = [&](double t, double lf, double lh,
                              std::span<const PersonObservation> obs) {
    const double l = loss(Camera(std::exp(lf), t, std::exp(lh), image), obs, p);
    if (!(l < best)) return false;
    best = l;
    bt = t;
    blf = lf;
    blh = lh;
    return true;
  };
  for (int it = 0; it < tilt_steps; ++it) {
    const double t = 2.5 * it;
    for (int jf = 0; jf < f_steps; ++jf) {
      const double lf = fixed_f ? std::log(focal_of_fov(*p.fov_deg))
                                : log_f_lo + (log_f_hi - log_f_lo) * jf / (f_steps - 1);
      for (int jh = 0; jh < h_steps; ++jh) {
        const double lh = log_h_lo + (log_h_hi - log_h_lo) * jh / (h_steps - 1);
        try_camera(t, lf, lh, sample);
      }
    }
  }
  // Coordinate refinement on every observation, halving the steps.
  double dt = 1.25, dlf = fixed_f ? 0 : (log_f_hi - log_f_lo) / 27,
         dlh = (log_h_hi - log_h_lo) / 29;
  best = loss(Camera(std::exp(blf), bt, std::exp(blh), image), observations, p);
  for (int round = 0; round < 8; ++round) {
    bool moved = true;
    for (int guard = 0; moved && guard < 20; ++guard) {
      moved = false;
      for (int axis = 0; axis < 3; ++axis) {
        for (int sign = -1; sign <= 1; sign += 2) {
          double t = bt, lf = blf, lh = blh;
          if (axis == 0) t = std::clamp(bt + sign * dt, 0.0, p.max_tilt_deg);
          if (axis == 1) lf = blf + sign * dlf;
          if (axis == 2) lh = std::max(log_h_lo, blh + sign * dlh);
          if (t == bt && lf == blf && lh == blh) continue;
          moved |= try_camera(t, lf, lh, observations);
        }
      }
    }
    dt *= 0.5;
    dlf *= 0.5;
    dlh *= 0.5;
  }

  const Camera cam(std::exp(blf), bt, std::exp(blh), image);
  std::vector<double> errors;
  int inliers = 0;
  for (const PersonObservation& o : observations) {
    const Residual r = residual(cam, o, p);
    errors.push_back(r.head);
    inliers += r.valid && r.head <= p.inlier_fraction;
  }
  std::vector<double> angles;
  for (const PersonObservation& o : observations) {
    const Residual r = residual(cam, o, p, true);
    if (r.valid) angles.push_back(r.angle_deg);  // one the camera cannot see says nothing
  }
  if (angles.empty()) angles.push_back(90);
  const size_t half = angles.size() / 2;
  std::nth_element(angles.begin(), angles.begin() + static_cast<ptrdiff_t>(half), angles.end());
  std::nth_element(errors.begin(), errors.begin() + n / 2, errors.end());
  SizeFit fit;
  fit.focal_px = cam.f;
  fit.tilt_deg = bt;
  fit.camera_height_m = cam.h;
  fit.nadir_px = {cam.cx, cam.cy + cam.f * std::tan(bt * kDeg)};
  fit.observations = n;
  fit.inlier_share = static_cast<double>(inliers) / n;
  fit.median_error = errors[static_cast<size_t>(n / 2)];
  fit.median_angle_deg = angles[half];
  if (fit.median_angle_deg > p.max_median_angle_deg) {
    return Error{ErrorCode::BadInput,
                 fmt::format("the isolated people's streaks are {:.0f} deg off the best upright "
                             "camera's (median of {}; at most {:.0f}): the camera looks rolled, "
                             "or the regions are not upright people",
                             fit.median_angle_deg, n, p.max_median_angle_deg)};
  }
  if (fit.inlier_share < p.min_inlier_share) {
    return Error{ErrorCode::BadInput,
                 fmt::format("only {:.0f} % of {} isolated people agree with an upright camera "
                             "(best: tilt {:.1f} deg, height {:.2f} m, focal {:.0f} px): the "
                             "camera may be rolled, the floor not flat, or the regions not "
                             "single people",
                             100 * fit.inlier_share, n, bt, cam.h, cam.f)};
  }
  auto calib = upright_camera(cam.f, bt, cam.h, image);
  if (!calib) return calib.error();
  fit.calibration = std::move(*calib);
  return fit;
}

void collect_person_observations(const cv::Mat& clean_mask, std::vector<PersonObservation>& out,
                                 const ObservationParams& params) {
  if (clean_mask.empty() || clean_mask.type() != CV_8UC1) return;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(clean_mask, labels, stats, centroids, 8);
  const double max_area = params.max_area_fraction * static_cast<double>(clean_mask.total());
  std::vector<float> along;
  for (int i = 1; i < count; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < params.min_area_px || area > max_area) continue;
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const int b = params.border_px;
    if (box.x < b || box.y < b || box.x + box.width > clean_mask.cols - b ||
        box.y + box.height > clean_mask.rows - b) {
      continue;  // cut by the border: its ends are not the person's
    }
    const cv::Mat mine = labels(box) == i;
    const cv::Moments m = cv::moments(mine, true);
    if (m.m00 <= 0) continue;
    const double sxx = m.mu20 / m.m00, syy = m.mu02 / m.m00, sxy = m.mu11 / m.m00;
    const double tr = 0.5 * (sxx + syy);
    const double disc = std::sqrt(std::max(0.0, 0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy));
    const double l1 = tr + disc, l2 = std::max(1e-6, tr - disc);
    if (l1 < params.min_elongation * params.min_elongation * l2) continue;
    // Thinner than a person seen from any side: a shadow's edge, a railing, a painted line.
    if (l1 > params.max_elongation * params.max_elongation * l2) continue;
    const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
    const cv::Point2d axis(std::cos(angle), std::sin(angle));
    const cv::Point2d c(box.x + m.m10 / m.m00, box.y + m.m01 / m.m00);
    along.clear();
    for (int y = 0; y < box.height; ++y) {
      const uint8_t* row = mine.ptr<uint8_t>(y);
      for (int x = 0; x < box.width; ++x) {
        if (row[x] == 0) continue;
        along.push_back(
            static_cast<float>((box.x + x - c.x) * axis.x + (box.y + y - c.y) * axis.y));
      }
    }
    const auto k_lo = static_cast<ptrdiff_t>(0.02 * static_cast<double>(along.size()));
    const auto k_hi = static_cast<ptrdiff_t>(along.size()) - 1 - k_lo;
    std::nth_element(along.begin(), along.begin() + k_lo, along.end());
    const double lo = along[static_cast<size_t>(k_lo)];
    std::nth_element(along.begin(), along.begin() + k_hi, along.end());
    const double hi = along[static_cast<size_t>(k_hi)];
    PersonObservation o;
    o.end_a = cv::Point2f(c + lo * axis);
    o.end_b = cv::Point2f(c + hi * axis);
    o.width_px = static_cast<float>(4.0 * std::sqrt(l2));
    out.push_back(o);
  }
}

}  // namespace throng::vision
