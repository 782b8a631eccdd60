#include "throng/vision/head_detector.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "throng/paths/content_dir.hpp"

namespace throng::vision {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "throng-head-detector";
constexpr int kVersion = 1;

// The feature layout this build computes; a model for any other is refused.
json feature_layout() {
  return json{{"descriptor", "slbp"},  {"lbp", "8,1"},    {"bins", kSlbpBins},
              {"window", kSlbpWindow}, {"grids", {2, 4}}, {"normalisation", "l1-sqrt"},
              {"dims", kSlbpDims}};
}

Error bad(const std::string& origin, const std::string& why) {
  return Error{ErrorCode::BadInput, fmt::format("head model {}: {}", origin, why)};
}

// 6 significant digits: the file stays small and reads back to exactly what it says.
double rounded(float v) {
  return std::stod(fmt::format("{:.6g}", v));
}

// Decision margin given to a blob detection that stands in for a missed head: below every
// head's (>= 0), so suppression keeps a head over it.
constexpr float kStandInMargin = -1.0f;

// sqrt of a region's bin count (0..256 for a 16 x 16 region).
const std::array<float, 257>& sqrt_table() {
  static const std::array<float, 257> table = [] {
    std::array<float, 257> t{};
    for (size_t i = 0; i < t.size(); ++i) t[i] = std::sqrt(static_cast<float>(i));
    return t;
  }();
  return table;
}

}  // namespace

size_t HeadModel::segment_index(double tilt_deg) const {
  for (size_t i = 0; i + 1 < segments.size(); ++i)
    if (tilt_deg < segments[i].max_tilt_deg) return i;
  return segments.empty() ? 0 : segments.size() - 1;
}

const HeadSegment& HeadModel::segment_for(double tilt_deg) const {
  return segments.at(segment_index(tilt_deg));
}

float HeadModel::decision(const HeadSegment& segment, const float* descriptor) {
  double acc = segment.bias;
  for (size_t k = 0; k < segment.weights.size(); ++k) acc += segment.weights[k] * descriptor[k];
  return static_cast<float>(acc);
}

float HikStage::decision(const float* x) const {
  double acc = bias;
  constexpr float kSpan = kHikKnots - 1;
  for (size_t k = 0; k < static_cast<size_t>(kSlbpDims); ++k) {
    const float* h = &table[k * kHikKnots];
    const float t = std::clamp(x[k], 0.0f, 1.0f) * kSpan;
    const int i = std::min(static_cast<int>(t), kHikKnots - 2);
    const float f = t - static_cast<float>(i);
    acc += h[i] + (h[i + 1] - h[i]) * f;
  }
  return static_cast<float>(acc);
}

float HeadModel::margin(const HeadSegment& s, const float* descriptor) {
  const float linear = decision(s, descriptor) - s.threshold;
  if (linear < 0 || !s.hik) return linear;
  return s.hik->decision(descriptor) - s.hik->threshold;
}

Result<HeadModel> HeadModel::parse(const std::string& text, const std::string& origin) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    return bad(origin, std::string("not JSON: ") + e.what());
  }
  try {
    if (!j.is_object() || j.value("format", "") != kFormat)
      return bad(origin,
                 fmt::format("not a head detector model (\"format\" is not \"{}\")", kFormat));
    if (!j.at("version").is_number_integer()) return bad(origin, "\"version\" is not an integer");
    const int version = j.at("version").get<int>();
    if (version != kVersion)
      return bad(origin, fmt::format("version {}, this build reads version {}", version, kVersion));
    const json& features = j.at("features");
    if (features != feature_layout()) {
      return bad(origin, fmt::format("trained for features {}, this build computes {}",
                                     features.dump(), feature_layout().dump()));
    }
    HeadModel m;
    const json& w = j.at("window");
    m.window.window_m = w.at("window_m").get<float>();
    m.window.scale_height_m = w.at("scale_height_m").get<float>();
    m.window.head_height_m = w.at("head_height_m").get<float>();
    m.window.body_height_m = w.at("body_height_m").get<float>();
    m.window.min_axis_px = w.at("min_axis_px").get<float>();
    m.window.smooth_sigma_px = w.at("smooth_sigma_px").get<float>();
    if (!(m.window.window_m > 0.05f && m.window.window_m < 5) ||
        !(m.window.scale_height_m >= 0 && m.window.scale_height_m < 3) ||
        !(m.window.head_height_m >= 0 && m.window.head_height_m < 3) ||
        !(m.window.body_height_m > 0 && m.window.body_height_m < 3) ||
        !(m.window.min_axis_px >= 0) ||
        !(m.window.smooth_sigma_px >= 0 && m.window.smooth_sigma_px <= kMaxSmoothSigmaPx)) {
      return bad(origin, "window parameters out of range: " + w.dump());
    }
    m.provenance = j.value("provenance", "");
    const json& segs = j.at("segments");
    if (!segs.is_array() || segs.empty()) return bad(origin, "no segments");
    float previous = 0;
    for (const json& s : segs) {
      HeadSegment seg;
      seg.max_tilt_deg = s.at("max_tilt_deg").get<float>();
      seg.bias = s.at("bias").get<float>();
      seg.threshold = s.at("threshold").get<float>();
      seg.weights = s.at("weights").get<std::vector<float>>();
      const size_t i = m.segments.size();
      if (!(seg.max_tilt_deg > previous && seg.max_tilt_deg <= 90))
        return bad(origin, fmt::format("segment {}: max_tilt_deg {} not in ({}, 90]", i,
                                       seg.max_tilt_deg, previous));
      if (seg.weights.size() != static_cast<size_t>(kSlbpDims))
        return bad(origin, fmt::format("segment {}: {} weights, the descriptor has {}", i,
                                       seg.weights.size(), kSlbpDims));
      const bool finite = std::isfinite(seg.bias) && std::isfinite(seg.threshold) &&
                          std::all_of(seg.weights.begin(), seg.weights.end(),
                                      [](float v) { return std::isfinite(v); });
      if (!finite) return bad(origin, fmt::format("segment {}: non-finite values", i));
      if (s.contains("hik")) {
        const json& h = s.at("hik");
        HikStage hik;
        hik.bias = h.at("bias").get<float>();
        hik.threshold = h.at("threshold").get<float>();
        if (!h.at("knots").is_number_integer() || h.at("knots").get<int>() != kHikKnots)
          return bad(origin, fmt::format("segment {}: HIK tables of {} knots, this build reads {}",
                                         i, h.at("knots").get<int>(), kHikKnots));
        hik.table = h.at("table").get<std::vector<float>>();
        if (hik.table.size() != static_cast<size_t>(kSlbpDims) * kHikKnots)
          return bad(origin, fmt::format("segment {}: HIK table of {} values, expected {}", i,
                                         hik.table.size(), kSlbpDims * kHikKnots));
        const bool ok = std::isfinite(hik.bias) && std::isfinite(hik.threshold) &&
                        std::all_of(hik.table.begin(), hik.table.end(),
                                    [](float v) { return std::isfinite(v); });
        if (!ok) return bad(origin, fmt::format("segment {}: non-finite HIK values", i));
        seg.hik = std::move(hik);
      }
      previous = seg.max_tilt_deg;
      m.segments.push_back(std::move(seg));
    }
    return m;
  } catch (const json::exception& e) {
    return bad(origin, std::string("malformed: ") + e.what());
  }
}

Result<HeadModel> HeadModel::load(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    return Error{ErrorCode::NotFound,
                 fmt::format("head model {}: cannot open the file", file.string())};
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse(buffer.str(), file.string());
}

std::string HeadModel::to_json() const {
  json segs = json::array();
  for (const HeadSegment& s : segments) {
    json w = json::array();
    for (float v : s.weights) w.push_back(rounded(v));
    json seg{{"max_tilt_deg", rounded(s.max_tilt_deg)},
             {"bias", rounded(s.bias)},
             {"threshold", rounded(s.threshold)},
             {"weights", std::move(w)}};
    if (s.hik) {
      json t = json::array();
      for (float v : s.hik->table) t.push_back(rounded(v));
      seg["hik"] = {{"knots", kHikKnots},
                    {"bias", rounded(s.hik->bias)},
                    {"threshold", rounded(s.hik->threshold)},
                    {"table", std::move(t)}};
    }
    segs.push_back(std::move(seg));
  }
  const json j{{"format", kFormat},
               {"version", kVersion},
               {"features", feature_layout()},
               {"window",
                {{"window_m", rounded(window.window_m)},
                 {"scale_height_m", rounded(window.scale_height_m)},
                 {"head_height_m", rounded(window.head_height_m)},
                 {"body_height_m", rounded(window.body_height_m)},
                 {"min_axis_px", rounded(window.min_axis_px)},
                 {"smooth_sigma_px", rounded(window.smooth_sigma_px)}}},
               {"provenance", provenance},
               {"segments", std::move(segs)}};
  return j.dump();
}

Status HeadModel::save(const std::filesystem::path& file) const {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) return Error{ErrorCode::Io, fmt::format("head model {}: cannot write", file.string())};
  out << to_json() << "\n";
  out.close();
  if (!out) return Error{ErrorCode::Io, fmt::format("head model {}: write failed", file.string())};
  return Ok{};
}

std::filesystem::path default_head_model_path() {
  return throng::paths::shipped_file(std::filesystem::path("content") / "models" /
                                     "head-slbp.json");
}

Status validate_head_params(const HeadDetectorParams& p) {
  auto out_of_range = [](const char* name, double v, const char* range) {
    return Error{ErrorCode::BadInput, fmt::format("heads.{} {} out of range {}", name, v, range)};
  };
  if (p.stride_px < 1 || p.stride_px > 8 || 8 % p.stride_px != 0)
    return out_of_range("stride_px", p.stride_px, "{1, 2, 4, 8}");
  if (!(std::abs(p.threshold_offset) <= 10))
    return out_of_range("threshold_offset", p.threshold_offset, "[-10, 10]");
  if (!(p.nms_m > 0 && p.nms_m <= 2)) return out_of_range("nms_m", p.nms_m, "(0, 2]");
  if (!(p.min_foreground >= 0 && p.min_foreground <= 1))
    return out_of_range("min_foreground", p.min_foreground, "[0, 1]");
  if (p.min_region_px < 0) return out_of_range("min_region_px", p.min_region_px, ">= 0");
  if (p.extra_per_region < 0 || p.extra_per_region > 8)
    return out_of_range("extra_per_region", p.extra_per_region, "[0, 8]");
  if (!(p.snap_m >= 0 && p.snap_m <= 2)) return out_of_range("snap_m", p.snap_m, "[0, 2]");
  if (!(p.coarse_slack <= 10)) return out_of_range("coarse_slack", p.coarse_slack, "<= 10");
  if (!(p.roi_margin >= 0 && p.roi_margin <= 2))
    return out_of_range("roi_margin", p.roi_margin, "[0, 2]");
  return Ok{};
}

namespace {

// Visits a window's 20 S-LBP region histograms in the descriptor's order (slbp.hpp: the 2 x 2
// regions of 16 px, four cells each, then the 4 x 4 of 8 px, one cell each) as
// visit(region, counts, |counts|_1).
template <class Visit>
void for_each_region(const SlbpCells& cells, cv::Point top_left, Visit&& visit) {
  constexpr int kCell = SlbpCells::kCell;
  const uint8_t* cell[4][4];
  for (int gy = 0; gy < 4; ++gy)
    for (int gx = 0; gx < 4; ++gx)
      cell[gy][gx] = cells.cell(top_left.x + gx * kCell, top_left.y + gy * kCell);
  std::array<int, kSlbpBins> v{};
  for (int ry = 0; ry < 2; ++ry)
    for (int rx = 0; rx < 2; ++rx) {
      const uint8_t* a = cell[2 * ry][2 * rx];
      const uint8_t* b = cell[2 * ry][2 * rx + 1];
      const uint8_t* c = cell[2 * ry + 1][2 * rx];
      const uint8_t* d = cell[2 * ry + 1][2 * rx + 1];
      int l1 = 0;
      for (size_t k = 0; k < kSlbpBins; ++k) l1 += v[k] = a[k] + b[k] + c[k] + d[k];
      visit(ry * 2 + rx, v.data(), l1);
    }
  for (int gy = 0; gy < 4; ++gy)
    for (int gx = 0; gx < 4; ++gx) {
      int l1 = 0;
      for (size_t k = 0; k < kSlbpBins; ++k) l1 += v[k] = cell[gy][gx][k];
      visit(4 + gy * 4 + gx, v.data(), l1);
    }
}

}  // namespace

float HeadDetector::window_decision(const SlbpCells& cells, cv::Point top_left,
                                    const HeadSegment& segment) {
  // Seed eq. 6 per region, rearranged: w . sqrt(v / (|v|_1 + e)) = (w . sqrt(v)) /
  // sqrt(|v|_1 + e), with sqrt(v) from a table: no division or sqrt per bin.
  const auto& sq = sqrt_table();
  double acc = segment.bias;
  for_each_region(cells, top_left, [&](int region, const int* v, int l1) {
    if (l1 == 0) return;
    const float* wr = segment.weights.data() + region * kSlbpBins;
    float dot = 0;
    for (int k = 0; k < kSlbpBins; ++k) dot += wr[k] * sq[static_cast<size_t>(v[k])];
    acc += dot / std::sqrt(static_cast<double>(l1) + 1e-6);
  });
  return static_cast<float>(acc);
}

void HeadDetector::window_descriptor(const SlbpCells& cells, cv::Point top_left, float* out) {
  const auto& sq = sqrt_table();
  for_each_region(cells, top_left, [&](int region, const int* v, int l1) {  // seed eq. 6
    const float inv = l1 > 0 ? static_cast<float>(1.0 / std::sqrt(l1 + 1e-6)) : 0.0f;
    float* f = out + region * kSlbpBins;
    for (int k = 0; k < kSlbpBins; ++k) f[k] = sq[static_cast<size_t>(v[k])] * inv;
  });
}

HeadDetector::HeadDetector(HeadModel model, HeadDetectorParams params, BlobParams blobs)
    : model_(std::move(model)), params_(params), blobs_(blobs) {}

void HeadDetector::suppress(std::vector<Candidate>& in, size_t limit,
                            std::vector<Candidate>& out) const {
  // Best first; ties in image order, for determinism.
  std::stable_sort(in.begin(), in.end(), [](const Candidate& a, const Candidate& b) {
    if (a.margin != b.margin) return a.margin > b.margin;
    if (a.image.y != b.image.y) return a.image.y < b.image.y;
    return a.image.x < b.image.x;
  });
  const float r2 = params_.nms_m * params_.nms_m;
  const size_t first = out.size();
  for (const Candidate& c : in) {
    if (out.size() - first >= limit) break;
    const bool suppressed = std::any_of(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
                                        [&](const Candidate& d) {
                                          const cv::Point2f delta = d.floor - c.floor;
                                          return delta.dot(delta) < r2;
                                        });
    if (!suppressed) out.push_back(c);
  }
}

HeadDetector::Candidate HeadDetector::stand_in(const Detection& blob) {
  Candidate c;
  c.image = blob.image_point;
  c.floor = blob.floor;
  c.box = blob.box;
  c.margin = kStandInMargin;
  return c;
}

void HeadDetector::snap_region(const std::vector<size_t>& blobs) {
  kept_.clear();
  suppress(region_candidates_, region_candidates_.size(), kept_);
  const bool evidence =
      !kept_.empty() || !params_.reject_headless || best_margin_ >= params_.headless_min_margin;
  if (!evidence) return;
  // The region's blob detections, each moved to the nearest unclaimed head within snap_m of it
  // (greedy, nearest pairs first); a blob with no head near keeps its own position.
  struct Pair {
    float d2;
    size_t blob, head;
  };
  std::vector<Pair> pairs;
  const float r2 = params_.snap_m * params_.snap_m;
  for (size_t i = 0; i < blobs.size(); ++i)
    for (size_t h = 0; h < kept_.size(); ++h) {
      const cv::Point2f delta = kept_[h].floor - blob_detections_[blobs[i]].floor;
      const float d2 = delta.dot(delta);
      if (d2 < r2) pairs.push_back({d2, i, h});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.d2 != b.d2) return a.d2 < b.d2;
    return a.blob != b.blob ? a.blob < b.blob : a.head < b.head;
  });
  std::vector<int> head_of(blobs.size(), -1);
  std::vector<uint8_t> used(kept_.size(), 0);
  for (const Pair& p : pairs) {
    if (head_of[p.blob] >= 0 || used[p.head]) continue;
    head_of[p.blob] = static_cast<int>(p.head);
    used[p.head] = 1;
  }
  for (size_t i = 0; i < blobs.size(); ++i) {
    const Detection& b = blob_detections_[blobs[i]];
    if (head_of[i] >= 0) {
      // Where the person is from the head; the person's extent in the image from the blob
      // (the window covers head and shoulders only).
      Candidate c = kept_[static_cast<size_t>(head_of[i])];
      c.box = b.box;
      candidates_.push_back(c);
    } else {
      candidates_.push_back(stand_in(b));
    }
  }
}

std::vector<Detection> HeadDetector::detect(const cv::Mat& gray, const cv::Mat& clean_mask,
                                            const Calibration& calib) {
  candidates_.clear();
  windows_ = 0;
  if (gray.empty() || gray.type() != CV_8UC1 || clean_mask.size() != gray.size() ||
      clean_mask.type() != CV_8UC1 || model_.segments.empty()) {
    return {};
  }
  label_regions(clean_mask, regions_);
  const cv::Mat& stats = regions_.stats;
  const bool snap = params_.snap_m > 0;
  blobs_of_region_.assign(static_cast<size_t>(std::max(regions_.count, 1)), {});
  if (snap) {
    blob_detections_ = find_blobs_in_regions(regions_, calib, blobs_, &blob_region_);
    for (size_t b = 0; b < blob_detections_.size(); ++b)
      blobs_of_region_[static_cast<size_t>(blob_region_[b])].push_back(b);
  }
  for (int i = 1; i < regions_.count; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < params_.min_region_px) continue;
    const cv::Rect bbox(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const cv::Point2f centroid(static_cast<float>(regions_.centroids.at<double>(i, 0)),
                               static_cast<float>(regions_.centroids.at<double>(i, 1)));
    int max_heads = 64;
    if (params_.cap_by_area) {
      const cv::Point2f floor = calib.image_to_floor(centroid, blobs_.point_height_m);
      const double expected = expected_person_area_px(calib, floor, blobs_);
      if (!(expected > 0)) continue;
      const int people = people_in_region(area / expected, blobs_);
      if (people == 0) continue;
      max_heads = people + params_.extra_per_region;
    }
    region_candidates_.clear();
    search_region(gray, calib, bbox, i, centroid, max_heads);
    if (snap)
      snap_region(blobs_of_region_[static_cast<size_t>(i)]);
    else
      suppress(region_candidates_, static_cast<size_t>(max_heads), candidates_);
  }

  // Regions' grown boxes overlap: a head near two regions is one head.
  kept_.clear();
  suppress(candidates_, candidates_.size(), kept_);
  std::vector<Detection> out;
  for (const Candidate& c : kept_) {
    Detection d;
    d.box = c.box;
    d.image_point = c.image;
    d.floor = c.floor;
    d.score = 1.0f / (1.0f + std::exp(-c.margin));
    out.push_back(d);
  }
  return out;
}

void HeadDetector::search_region(const cv::Mat& gray, const Calibration& calib,
                                 const cv::Rect& bbox, int label, cv::Point2f centroid,
                                 int max_heads) {
  best_margin_ = -std::numeric_limits<float>::infinity();
  if (max_heads <= 0) return;
  const HeadWindowParams& win = model_.window;
  // Where the region's people roughly stand: its centroid seen at chest height.
  const cv::Point2f floor = calib.image_to_floor(centroid, 0.75f * win.head_height_m);
  if (!std::isfinite(floor.x) || !std::isfinite(floor.y)) return;
  const HeadSegment& seg = model_.segment_for(view_tilt_deg(calib, floor, win));
  const float threshold = seg.threshold + params_.threshold_offset;

  // The region's box, grown so windows can centre on heads at its edge, in canonical pixels.
  cv::Matx23d a = canonical_transform(calib, floor, centroid, {0, 0}, win);
  const double scale = std::hypot(a(0, 0), a(1, 0));  // canonical px per image px
  if (!(scale > 0) || !std::isfinite(scale)) return;
  const double grow = params_.roi_margin * kSlbpWindow / scale;
  const double x0 = bbox.x - grow, y0 = bbox.y - grow;
  const double x1 = bbox.x + bbox.width + grow, y1 = bbox.y + bbox.height + grow;
  double cmin_x = 1e30, cmin_y = 1e30, cmax_x = -1e30, cmax_y = -1e30;
  for (const cv::Point2d p :
       {cv::Point2d(x0, y0), cv::Point2d(x1, y0), cv::Point2d(x0, y1), cv::Point2d(x1, y1)}) {
    const double cx = a(0, 0) * p.x + a(0, 1) * p.y + a(0, 2);
    const double cy = a(1, 0) * p.x + a(1, 1) * p.y + a(1, 2);
    cmin_x = std::min(cmin_x, cx), cmax_x = std::max(cmax_x, cx);
    cmin_y = std::min(cmin_y, cy), cmax_y = std::max(cmax_y, cy);
  }
  // A region larger than a crowd of 8 x 8 heads is not one group of people: search its centre.
  constexpr double kMaxSide = 8.0 * kSlbpWindow;
  const double half_w = std::min(cmax_x - cmin_x, kMaxSide) / 2 + 1;
  const double half_h = std::min(cmax_y - cmin_y, kMaxSide) / 2 + 1;
  const double mid_x = (cmin_x + cmax_x) / 2, mid_y = (cmin_y + cmax_y) / 2;
  const cv::Size size(static_cast<int>(std::ceil(2 * half_w)),
                      static_cast<int>(std::ceil(2 * half_h)));
  if (size.width < kSlbpWindow + 2 || size.height < kSlbpWindow + 2) return;
  a(0, 2) += half_w - mid_x;
  a(1, 2) += half_h - mid_y;
  cv::warpAffine(gray, canon_, a, size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  prepare_canonical(canon_, win);
  // This region's pixels only: a neighbour's head is the neighbour's to find.
  const cv::Rect src =
      cv::Rect(
          cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
          cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1)) &
      cv::Rect(0, 0, regions_.labels.cols, regions_.labels.rows);
  cv::compare(regions_.labels(src), label, region_mask_, cv::CMP_EQ);
  cv::Matx23d a_src = a;  // the same transform, for coordinates relative to src
  a_src(0, 2) += a(0, 0) * src.x + a(0, 1) * src.y;
  a_src(1, 2) += a(1, 0) * src.x + a(1, 1) * src.y;
  cv::warpAffine(region_mask_, canon_fg_, a_src, size, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  lbp_codes(canon_, codes_);
  cells_.build(codes_, params_.stride_px);
  cv::integral(canon_fg_, fg_integral_, CV_32S);

  cv::Matx23d to_image;
  cv::invertAffineTransform(a, to_image);
  auto map_back = [&](double cx, double cy) {
    return cv::Point2f(
        static_cast<float>(to_image(0, 0) * cx + to_image(0, 1) * cy + to_image(0, 2)),
        static_cast<float>(to_image(1, 0) * cx + to_image(1, 1) * cy + to_image(1, 2)));
  };

  constexpr int kCentre = kSlbpWindow / 2, kQuarter = kSlbpWindow / 4;
  const int min_fg =
      static_cast<int>(std::ceil(params_.min_foreground * 255.0 * kCentre * kCentre));
  // Windows start one stride in, so that their LBP codes see real neighbours; on the cells'
  // lattice. Coarse to fine: windows two strides apart first; around each that comes within
  // coarse_slack of the threshold, its eight neighbours one stride away. A head's decision
  // falls off over several pixels, so its peak is never more than a stride from a coarse
  // window that is close to it.
  const int step = params_.stride_px;
  const int lattice_w = size.width / step + 1, lattice_h = size.height / step + 1;
  visited_.assign(static_cast<size_t>(lattice_w) * static_cast<size_t>(lattice_h), 0);
  // Decision minus threshold of the window at (x, y), or -inf when not scored.
  auto score = [&](int x, int y) -> float {
    constexpr float kNone = -std::numeric_limits<float>::infinity();
    if (x < step || y < step || x + kSlbpWindow + 1 > size.width ||
        y + kSlbpWindow + 1 > size.height)
      return kNone;
    uint8_t& seen = visited_[static_cast<size_t>(y / step) * static_cast<size_t>(lattice_w) +
                             static_cast<size_t>(x / step)];
    if (seen) return kNone;
    seen = 1;
    const int fx = x + kQuarter, fy = y + kQuarter;
    const int fg = fg_integral_.at<int32_t>(fy + kCentre, fx + kCentre) -
                   fg_integral_.at<int32_t>(fy, fx + kCentre) -
                   fg_integral_.at<int32_t>(fy + kCentre, fx) + fg_integral_.at<int32_t>(fy, fx);
    if (fg < min_fg || fg == 0) return kNone;
    ++windows_;
    float margin = window_decision(cells_, {x, y}, seg) - threshold;
    if (margin < 0) {
      best_margin_ = std::max(best_margin_, margin);
      return margin;
    }
    if (seg.hik) {
      descriptor_.resize(kSlbpDims);
      window_descriptor(cells_, {x, y}, descriptor_.data());
      const float second =
          seg.hik->decision(descriptor_.data()) - seg.hik->threshold - params_.threshold_offset;
      best_margin_ = std::max(best_margin_, second);  // the cascade's verdict is the evidence
      if (second < 0) return margin;                  // near a head for the coarse search, not one
      margin = second;
    }
    best_margin_ = std::max(best_margin_, margin);
    Candidate c;
    c.image = map_back(x + kCentre, y + kCentre);
    c.floor = calib.image_to_floor(c.image, win.head_height_m);
    if (!std::isfinite(c.floor.x) || !std::isfinite(c.floor.y)) return margin;
    float bx0 = 1e30f, by0 = 1e30f, bx1 = -1e30f, by1 = -1e30f;
    for (const cv::Point2f p :
         {map_back(x, y), map_back(x + kSlbpWindow, y), map_back(x, y + kSlbpWindow),
          map_back(x + kSlbpWindow, y + kSlbpWindow)}) {
      bx0 = std::min(bx0, p.x), bx1 = std::max(bx1, p.x);
      by0 = std::min(by0, p.y), by1 = std::max(by1, p.y);
    }
    c.box = cv::Rect2f(bx0, by0, bx1 - bx0, by1 - by0);
    c.margin = margin;
    region_candidates_.push_back(c);
    return margin;
  };
  const bool coarse = params_.coarse_slack >= 0;
  const int outer = coarse ? 2 * step : step;
  for (int y = step; y + kSlbpWindow + 1 <= size.height; y += outer) {
    for (int x = step; x + kSlbpWindow + 1 <= size.width; x += outer) {
      const float m = score(x, y);
      if (!coarse || !(m >= -params_.coarse_slack)) continue;
      for (int dy = -step; dy <= step; dy += step)
        for (int dx = -step; dx <= step; dx += step)
          if (dx != 0 || dy != 0) score(x + dx, y + dy);
    }
  }
}

}  // namespace throng::vision
