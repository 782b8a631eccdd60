// Foreground regions to detections (blobs.hpp).
#include "throng/vision/blobs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace throng::vision {

double expected_person_area_px(const Calibration& calib, cv::Point2f floor,
                               const BlobParams& params) {
  const double ppm = calib.pixels_per_metre(floor);
  const double cam = calib.geometry().height_m;
  double scale = ppm;
  double lean_area = 0;
  if (cam > params.shoulder_height_m && cam > 0) {
    scale *= cam / (cam - params.shoulder_height_m);
    const cv::Point2d d = cv::Point2d(floor) - calib.geometry().nadir;
    const double r = std::sqrt(d.dot(d));
    lean_area = params.lean * params.footprint_width_m * params.body_height_m * r / cam;
  }
  const double area_m2 = params.footprint_width_m * params.footprint_depth_m + lean_area;
  return scale * scale * area_m2;
}

namespace {

float area_score(double ratio) {
  const double s = ratio <= 1 ? ratio : 1 / ratio;
  return static_cast<float>(std::clamp(s, 1e-3, 1.0));
}

// Deterministic k-means on pixel coordinates: farthest-point seeding from the pixel farthest
// from the centroid, then Lloyd iterations. Returns each pixel's cluster.
std::vector<int> split_pixels(const std::vector<cv::Point>& pts, int k) {
  const size_t n = pts.size();
  cv::Point2d mean(0, 0);
  for (const auto& p : pts) mean += cv::Point2d(p);
  mean *= 1.0 / static_cast<double>(n);
  auto d2 = [](cv::Point2d a, cv::Point2d b) { return (a - b).dot(a - b); };
  auto farthest = [&](const std::vector<double>& dist) {
    return static_cast<size_t>(std::max_element(dist.begin(), dist.end()) - dist.begin());
  };
  std::vector<double> nearest(n);
  for (size_t i = 0; i < n; ++i) nearest[i] = d2(cv::Point2d(pts[i]), mean);
  std::vector<cv::Point2d> centres{cv::Point2d(pts[farthest(nearest)])};
  for (size_t i = 0; i < n; ++i) nearest[i] = d2(cv::Point2d(pts[i]), centres[0]);
  while (static_cast<int>(centres.size()) < k) {
    centres.emplace_back(pts[farthest(nearest)]);
    for (size_t i = 0; i < n; ++i)
      nearest[i] = std::min(nearest[i], d2(cv::Point2d(pts[i]), centres.back()));
  }
  std::vector<int> label(n, 0);
  for (int iter = 0; iter < 15; ++iter) {
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      int best = 0;
      double bd = std::numeric_limits<double>::max();
      for (int c = 0; c < k; ++c) {
        const cv::Point2d d = cv::Point2d(pts[i]) - centres[static_cast<size_t>(c)];
        if (d.dot(d) < bd) {
          bd = d.dot(d);
          best = c;
        }
      }
      changed |= label[i] != best;
      label[i] = best;
    }
    std::vector<cv::Point2d> sum(static_cast<size_t>(k), cv::Point2d(0, 0));
    std::vector<int> cnt(static_cast<size_t>(k), 0);
    for (size_t i = 0; i < n; ++i) {
      sum[static_cast<size_t>(label[i])] += cv::Point2d(pts[i]);
      ++cnt[static_cast<size_t>(label[i])];
    }
    for (int c = 0; c < k; ++c)
      if (cnt[static_cast<size_t>(c)] > 0)
        centres[static_cast<size_t>(c)] =
            sum[static_cast<size_t>(c)] * (1.0 / cnt[static_cast<size_t>(c)]);
    if (!changed && iter > 0) break;
  }
  return label;
}

// The floor point of one person's pixels (blobs.hpp: "Where the person stands").
cv::Point2f person_floor(const std::vector<cv::Point>& pts, cv::Point2f centroid,
                         const Calibration& calib, const BlobParams& params,
                         std::vector<float>& scratch) {
  const CameraGeometry& g = calib.geometry();
  const cv::Point2f fallback = calib.image_to_floor(centroid, params.point_height_m);
  if (!(g.height_m > params.body_height_m) || pts.empty()) return fallback;
  const cv::Point2f nadir_px = calib.floor_to_image(cv::Point2f(g.nadir), 0);
  cv::Point2f axis = centroid - nadir_px;
  const float len = std::hypot(axis.x, axis.y);
  if (!(len >= params.radial_min_px)) return fallback;
  axis *= 1.0f / len;
  scratch.clear();
  for (const cv::Point& p : pts) scratch.push_back((cv::Point2f(p) - centroid).dot(axis));
  const size_t n = scratch.size();
  const size_t lo =
      std::min(n - 1, static_cast<size_t>(params.end_percentile * static_cast<float>(n)));
  const size_t hi = n - 1 - lo;
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(lo),
                   scratch.end());
  const float t_near = scratch[lo];
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(hi),
                   scratch.end());
  const float t_far = scratch[hi];
  const cv::Point2f near_floor = calib.image_to_floor(centroid + axis * t_near, 0);
  const cv::Point2f far_floor = calib.image_to_floor(centroid + axis * t_far, params.body_height_m);
  // The radial direction on the floor, from the nadir out through the person (not from one
  // end to the other: a far end cut by the border, mapped at head height, can fall short of
  // the near end).
  cv::Point2f radial = calib.image_to_floor(centroid, 0) - cv::Point2f(g.nadir);
  const float span = std::hypot(radial.x, radial.y);
  if (!(span > 1e-4f)) return fallback;
  radial *= 1.0f / span;
  const cv::Point2f from_feet = near_floor + radial * params.feet_offset_m;
  const cv::Point2f from_head = far_floor - radial * params.head_radius_m;
  // An end cut off by the image border says nothing about where the person stands.
  const cv::Size size = calib.image_size();
  auto clipped = [&](cv::Point2f p) {
    const float m = params.border_px;
    return size.width > 0 && (p.x < m || p.y < m || p.x > static_cast<float>(size.width) - 1 - m ||
                              p.y > static_cast<float>(size.height) - 1 - m);
  };
  const bool near_cut = clipped(centroid + axis * t_near);
  const bool far_cut = clipped(centroid + axis * t_far);
  if (near_cut && far_cut) return fallback;
  if (far_cut) return from_feet;
  if (near_cut) return from_head;
  return params.head_weight * from_head + (1.0f - params.head_weight) * from_feet;
}

cv::Mat disk(int r) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
}

}  // namespace

void clean_foreground(const cv::Mat& fg_mask, const BlobParams& params, cv::Mat& out) {
  if (fg_mask.empty() || fg_mask.type() != CV_8UC1) {
    out.release();
    return;
  }
  cv::compare(fg_mask, 0, out, cv::CMP_NE);
  if (params.open_radius > 0) cv::morphologyEx(out, out, cv::MORPH_OPEN, disk(params.open_radius));
  if (params.close_radius > 0)
    cv::morphologyEx(out, out, cv::MORPH_CLOSE, disk(params.close_radius));
}

std::vector<Detection> find_blobs(const cv::Mat& fg_mask, const Calibration& calib,
                                  const BlobParams& params) {
  cv::Mat m;
  clean_foreground(fg_mask, params, m);
  return find_blobs_in_clean_mask(m, calib, params);
}

void label_regions(const cv::Mat& clean_mask, Regions& out) {
  out.count = 0;
  if (clean_mask.empty() || clean_mask.type() != CV_8UC1) return;
  out.count =
      cv::connectedComponentsWithStats(clean_mask, out.labels, out.stats, out.centroids, 8, CV_32S);
}

int people_in_region(double ratio, const BlobParams& params) {
  if (!(ratio >= params.min_area_ratio)) return 0;
  if (ratio < params.split_ratio) return 1;
  return static_cast<int>(
      std::lround(std::clamp(ratio, 2.0, static_cast<double>(std::max(2, params.max_split)))));
}

std::vector<Detection> find_blobs_in_clean_mask(const cv::Mat& m, const Calibration& calib,
                                                const BlobParams& params) {
  Regions regions;
  label_regions(m, regions);
  return find_blobs_in_regions(regions, calib, params);
}

std::vector<Detection> find_blobs_in_regions(const Regions& regions, const Calibration& calib,
                                             const BlobParams& params,
                                             std::vector<int>* region_of) {
  std::vector<Detection> out;
  if (region_of) region_of->clear();
  const cv::Mat& labels = regions.labels;
  const cv::Mat& stats = regions.stats;
  const cv::Mat& centroids = regions.centroids;
  std::vector<cv::Point> pixels;
  std::vector<float> scratch;
  for (int l = 1; l < regions.count; ++l) {
    const int area = stats.at<int>(l, cv::CC_STAT_AREA);
    if (area < params.min_area_px) continue;
    const cv::Point2f c(static_cast<float>(centroids.at<double>(l, 0)),
                        static_cast<float>(centroids.at<double>(l, 1)));
    const cv::Point2f floor = calib.image_to_floor(c, params.point_height_m);
    const double expected = expected_person_area_px(calib, floor, params);
    if (!(expected > 0)) continue;
    const double ratio = area / expected;
    const int k = people_in_region(ratio, params);
    if (k == 0) continue;
    const cv::Rect box(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
                       stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT));
    std::vector<cv::Point>& pts = pixels;
    pts.clear();
    for (int y = box.y; y < box.y + box.height; ++y) {
      const int* row = labels.ptr<int>(y);
      for (int x = box.x; x < box.x + box.width; ++x)
        if (row[x] == l) pts.emplace_back(x, y);
    }
    if (k == 1) {
      out.push_back(
          {cv::Rect2f(box), c, person_floor(pts, c, calib, params, scratch), area_score(ratio)});
      if (region_of) region_of->push_back(l);
      continue;
    }
    const std::vector<int> part = split_pixels(pts, k);
    std::vector<cv::Point> member;
    for (int c2 = 0; c2 < k; ++c2) {
      cv::Point2d sum(0, 0);
      int cnt = 0;
      int x0 = std::numeric_limits<int>::max(), y0 = x0, x1 = -1, y1 = -1;
      for (size_t i = 0; i < pts.size(); ++i) {
        if (part[i] != c2) continue;
        sum += cv::Point2d(pts[i]);
        ++cnt;
        x0 = std::min(x0, pts[i].x);
        y0 = std::min(y0, pts[i].y);
        x1 = std::max(x1, pts[i].x);
        y1 = std::max(y1, pts[i].y);
      }
      if (cnt == 0) continue;
      const cv::Point2f pc(static_cast<float>(sum.x / cnt), static_cast<float>(sum.y / cnt));
      member.clear();
      for (size_t i = 0; i < pts.size(); ++i)
        if (part[i] == c2) member.push_back(pts[i]);
      const cv::Point2f pf = person_floor(member, pc, calib, params, scratch);
      const double pe = expected_person_area_px(calib, pf, params);
      const double pr = pe > 0 ? cnt / pe : 0;
      if (pr < params.min_area_ratio) continue;
      out.push_back({cv::Rect2f(static_cast<float>(x0), static_cast<float>(y0),
                                static_cast<float>(x1 - x0 + 1), static_cast<float>(y1 - y0 + 1)),
                     pc, pf, area_score(pr)});
      if (region_of) region_of->push_back(l);
    }
  }
  return out;
}

Status validate_blob_params(const BlobParams& p) {
  auto bad = [](const char* what) { return Status(Error{ErrorCode::BadInput, what}); };
  auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (p.open_radius < 0 || p.open_radius > 10) return bad("open_radius must be in [0, 10]");
  if (p.close_radius < 0 || p.close_radius > 10) return bad("close_radius must be in [0, 10]");
  if (!in(p.footprint_width_m, 0.05f, 3)) return bad("footprint_width_m must be in [0.05, 3]");
  if (!in(p.footprint_depth_m, 0.05f, 3)) return bad("footprint_depth_m must be in [0.05, 3]");
  if (!in(p.body_height_m, 0.5f, 2.5f)) return bad("body_height_m must be in [0.5, 2.5]");
  if (!in(p.shoulder_height_m, 0, p.body_height_m))
    return bad("shoulder_height_m must be in [0, body_height_m]");
  if (!in(p.lean, 0, 2)) return bad("lean must be in [0, 2]");
  if (!in(p.point_height_m, 0, p.body_height_m))
    return bad("point_height_m must be in [0, body_height_m]");
  if (!in(p.head_radius_m, 0, 0.5f)) return bad("head_radius_m must be in [0, 0.5]");
  if (!in(p.feet_offset_m, 0, 1)) return bad("feet_offset_m must be in [0, 1]");
  if (!in(p.end_percentile, 0, 0.2f)) return bad("end_percentile must be in [0, 0.2]");
  if (!in(p.radial_min_px, 0, 1000)) return bad("radial_min_px must be in [0, 1000]");
  if (!in(p.border_px, 0, 100)) return bad("border_px must be in [0, 100]");
  if (!in(p.head_weight, 0, 1)) return bad("head_weight must be in [0, 1]");
  if (!in(p.min_area_ratio, 0, 10)) return bad("min_area_ratio must be in [0, 10]");
  if (!in(p.split_ratio, 1, 100)) return bad("split_ratio must be in [1, 100]");
  if (p.max_split < 2 || p.max_split > 16) return bad("max_split must be in [2, 16]");
  if (p.min_area_px < 1 || p.min_area_px > 1000000) return bad("min_area_px must be in [1, 1e6]");
  return Ok{};
}

}  // namespace throng::vision
