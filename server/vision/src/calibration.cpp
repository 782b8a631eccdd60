// Calibration: image <-> floor homography, fisheye lens on points, camera height correction,
// and the camera file (JSON). See calibration.hpp for the model and docs/vision.md for the file.

#include "throng/vision/calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include "throng/vision/calibration_points.hpp"

namespace throng::vision {
namespace {

using json = nlohmann::json;

// A homography whose smallest singular value is below this fraction of its largest, once the
// image is scaled to [-1, 1] (so that pixels and metres do not make a good matrix look bad),
// folds the floor onto a line: rejected as ill-conditioned.
constexpr double kMinSingularRatio = 1e-9;
// Fisheye undistortion is iterative; more than OpenCV's default 10 iterations so that points
// near the edge of a wide lens round-trip to well under a hundredth of a pixel.
const cv::TermCriteria kUndistortCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 50,
                                          1e-12);

Error bad_input(std::string message) {
  return Error{ErrorCode::BadInput, std::move(message)};
}

bool finite(const cv::Matx33d& m) {
  return std::all_of(m.val, m.val + 9, [](double v) { return std::isfinite(v); });
}
bool finite(cv::Point2d p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

std::string format_matrix(const cv::Matx33d& m) {
  std::ostringstream s;
  s.precision(6);
  s << "[";
  for (int r = 0; r < 3; ++r) {
    s << (r ? "; " : "") << m(r, 0) << ", " << m(r, 1) << ", " << m(r, 2);
  }
  s << "]";
  return s.str();
}

cv::Point2d apply(const cv::Matx33d& h, cv::Point2d p) {
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  return {(h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / w,
          (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / w};
}

std::optional<std::string> check_lens(const LensModel& lens) {
  if (!finite(lens.K) ||
      !std::all_of(lens.D.val, lens.D.val + 4, [](double v) { return std::isfinite(v); })) {
    return "lens: K and D must be finite";
  }
  // No skew: cv::fisheye::undistortPoints ignores K(0, 1), so a skewed K would not round-trip.
  if (!(lens.K(0, 0) > 0) || !(lens.K(1, 1) > 0) || lens.K(0, 1) != 0 || lens.K(1, 0) != 0 ||
      lens.K(2, 0) != 0 || lens.K(2, 1) != 0 || lens.K(2, 2) != 1) {
    return "lens: K must be a camera matrix [fx, 0, cx; 0, fy, cy; 0, 0, 1] with fx, fy > 0";
  }
  return std::nullopt;
}

std::vector<cv::Point2d> undistort(const std::vector<cv::Point2d>& pixels, const LensModel& lens) {
  if (pixels.empty()) return {};
  std::vector<cv::Point2d> out;
  cv::fisheye::undistortPoints(pixels, out, lens.K, lens.D, cv::noArray(), lens.K,
                               kUndistortCriteria);
  return out;
}

cv::Point2d distort(cv::Point2d pixel, const LensModel& lens) {
  // distortPoints takes normalised coordinates (identity camera matrix), returns pixels.
  const cv::Vec3d n = lens.K.inv() * cv::Vec3d(pixel.x, pixel.y, 1.0);
  std::vector<cv::Point2d> in{{n[0] / n[2], n[1] / n[2]}};
  std::vector<cv::Point2d> out;
  cv::fisheye::distortPoints(in, out, lens.K, lens.D);
  return out[0];
}

// Twice the area of triangle abc.
double cross3(cv::Point2d a, cv::Point2d b, cv::Point2d c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Hartley normalisation: centroid to the origin, RMS distance sqrt(2). Empty when every point
// coincides.
std::vector<cv::Point2d> normalised(const std::vector<cv::Point2d>& pts) {
  cv::Point2d c(0, 0);
  for (const auto& p : pts) c += p;
  c *= 1.0 / static_cast<double>(pts.size());
  double sq = 0;
  for (const auto& p : pts) sq += (p - c).dot(p - c);
  const double rms = std::sqrt(sq / static_cast<double>(pts.size()));
  if (!(rms > 0)) return {};
  std::vector<cv::Point2d> out;
  out.reserve(pts.size());
  const double s = std::sqrt(2.0) / rms;
  for (const auto& p : pts) out.push_back((p - c) * s);
  return out;
}

constexpr double kMinNormalisedArea2 = 2e-3;  // twice the 1e-3 area of calibration_points.hpp

bool general_position(const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b,
                      const std::array<size_t, 4>& q) {
  constexpr std::array<std::array<int, 3>, 4> triples{{{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}};
  for (const auto& t : triples) {
    if (std::abs(cross3(a[q[t[0]]], a[q[t[1]]], a[q[t[2]]])) < kMinNormalisedArea2) return false;
    if (std::abs(cross3(b[q[t[0]]], b[q[t[1]]], b[q[t[2]]])) < kMinNormalisedArea2) return false;
  }
  return true;
}

// Some 4 points in general position in both sets. Exhaustive for up to 40 points (stops at the
// first good quadruple, so only degenerate sets cost the full C(40, 4) = 91,390 tests); beyond,
// a greedy pick (far pair, farthest from their line, best fourth) then the exhaustive search on
// the first 40.
bool has_general_quadruple(const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b) {
  const size_t n = a.size();
  if (n > 40) {
    size_t i = 0, j = 1;
    double best = -1;
    for (size_t k = 1; k < n; ++k) {
      const double d = cv::norm(a[k] - a[0]);
      if (d > best) best = d, j = k;
    }
    for (size_t k = 0; k < n; ++k) {
      const double d = cv::norm(a[k] - a[j]);
      if (d > best) best = d, i = k;
    }
    size_t k3 = 0;
    best = -1;
    for (size_t k = 0; k < n; ++k) {
      const double d = std::abs(cross3(a[i], a[j], a[k]));
      if (d > best) best = d, k3 = k;
    }
    for (size_t k = 0; k < n; ++k) {
      if (k != i && k != j && k != k3 && general_position(a, b, {i, j, k3, k})) return true;
    }
  }
  const size_t m = std::min<size_t>(n, 40);
  for (size_t i = 0; i < m; ++i)
    for (size_t j = i + 1; j < m; ++j)
      for (size_t k = j + 1; k < m; ++k)
        for (size_t l = k + 1; l < m; ++l)
          if (general_position(a, b, {i, j, k, l})) return true;
  return false;
}

// ---- JSON helpers: each error names the file and the field. ----

struct FileContext {
  std::string file;
  Error error(const std::string& field, const std::string& what) const {
    return bad_input("camera file " + file + ": field '" + field + "': " + what);
  }
};

std::optional<Error> read_number(const FileContext& ctx, const json& j, const std::string& field,
                                 double& out) {
  if (!j.is_number())
    return ctx.error(field, "expected a number, got " + std::string(j.type_name()));
  out = j.get<double>();
  if (!std::isfinite(out)) return ctx.error(field, "must be finite");
  return std::nullopt;
}

std::optional<Error> read_numbers(const FileContext& ctx, const json& j, const std::string& field,
                                  size_t count, double* out) {
  if (!j.is_array() || j.size() != count) {
    return ctx.error(field, "expected an array of " + std::to_string(count) + " numbers");
  }
  for (size_t i = 0; i < count; ++i) {
    if (auto e = read_number(ctx, j[i], field + "[" + std::to_string(i) + "]", out[i])) return e;
  }
  return std::nullopt;
}

std::optional<Error> reject_unknown(const FileContext& ctx, const json& obj,
                                    const std::string& where,
                                    std::initializer_list<const char*> known) {
  for (const auto& item : obj.items()) {
    const bool ok =
        std::any_of(known.begin(), known.end(), [&](const char* k) { return item.key() == k; });
    if (!ok) {
      std::string list;
      for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      return ctx.error(where + item.key(), "unknown key (expected one of: " + list + ")");
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> degenerate_points_reason(const std::vector<cv::Point2d>& image_points,
                                                    const std::vector<cv::Point2d>& floor_points) {
  if (image_points.size() != floor_points.size()) {
    return std::to_string(image_points.size()) + " image points but " +
           std::to_string(floor_points.size()) + " floor points";
  }
  if (image_points.size() < kMinHomographyPoints) {
    return "a homography needs at least 4 point pairs, got " + std::to_string(image_points.size());
  }
  for (size_t i = 0; i < image_points.size(); ++i) {
    if (!finite(image_points[i]) || !finite(floor_points[i])) {
      return "point pair " + std::to_string(i + 1) + " is not finite";
    }
  }
  const auto a = normalised(image_points);
  const auto b = normalised(floor_points);
  if (a.empty()) return "all image points coincide";
  if (b.empty()) return "all floor points coincide";
  if (!has_general_quadruple(a, b)) {
    return "no 4 of the points are in general position (collinear or repeated points, in the "
           "image or on the floor): a homography needs 4 points with no 3 on a line";
  }
  return std::nullopt;
}

Result<Calibration> Calibration::from_homography(const cv::Matx33d& image_to_floor,
                                                 cv::Size image_size, std::optional<LensModel> lens,
                                                 CameraGeometry geometry) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    return bad_input("calibration: image size " + std::to_string(image_size.width) + "x" +
                     std::to_string(image_size.height) + " is not positive");
  }
  if (!finite(image_to_floor)) {
    return bad_input("calibration: homography has non-finite entries " +
                     format_matrix(image_to_floor));
  }
  // Condition the matrix in normalised image coordinates (image -> [-1, 1]^2), then scale it to
  // unit norm: the singular values then say how close the map is to folding the floor.
  const double s = 2.0 / std::max(image_size.width, image_size.height);
  const cv::Matx33d to_pixels(1 / s, 0, image_size.width / 2.0, 0, 1 / s, image_size.height / 2.0,
                              0, 0, 1);
  cv::Matx33d hn = image_to_floor * to_pixels;
  const double norm = cv::norm(hn);
  if (!(norm > 0)) return bad_input("calibration: homography is zero");
  hn *= 1.0 / norm;
  cv::Matx31d w;
  cv::Matx33d u, vt;
  cv::SVD::compute(hn, w, u, vt);
  if (!(w(2) > kMinSingularRatio * w(0))) {
    return bad_input("calibration: homography " + format_matrix(image_to_floor) +
                     " is singular or ill-conditioned (singular value ratio " +
                     std::to_string(w(2) / w(0)) + ")");
  }
  const cv::Point2d centre =
      apply(image_to_floor, {image_size.width / 2.0, image_size.height / 2.0});
  if (!finite(centre)) {
    return bad_input("calibration: homography sends the image centre to infinity");
  }
  if (lens) {
    if (auto why = check_lens(*lens)) return bad_input("calibration: " + *why);
  }
  if (!std::isfinite(geometry.height_m) || geometry.height_m < 0) {
    return bad_input("calibration: camera height must be finite and >= 0");
  }
  if (!finite(geometry.nadir)) return bad_input("calibration: nadir must be finite");

  Calibration c;
  c.image_to_floor_ = image_to_floor;
  c.floor_to_image_ = image_to_floor.inv();
  if (!finite(c.floor_to_image_)) {
    return bad_input("calibration: homography " + format_matrix(image_to_floor) +
                     " cannot be inverted");
  }
  c.image_size_ = image_size;
  c.lens_ = lens;
  c.geometry_ = geometry;
  return c;
}

Result<Calibration> Calibration::from_points(const std::vector<cv::Point2d>& image_points,
                                             const std::vector<cv::Point2d>& floor_points,
                                             cv::Size image_size, std::optional<LensModel> lens,
                                             CameraGeometry geometry) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    return bad_input("calibration: image size " + std::to_string(image_size.width) + "x" +
                     std::to_string(image_size.height) + " is not positive");
  }
  if (lens) {
    if (auto why = check_lens(*lens)) return bad_input("calibration: " + *why);
  }
  for (size_t i = 0; i < image_points.size() && i < floor_points.size(); ++i) {
    if (!finite(image_points[i]) || !finite(floor_points[i])) {
      return bad_input("calibration: point pair " + std::to_string(i + 1) + " is not finite");
    }
  }
  std::vector<cv::Point2d> pixels = lens && image_points.size() == floor_points.size()
                                        ? undistort(image_points, *lens)
                                        : image_points;
  if (auto why = degenerate_points_reason(pixels, floor_points)) {
    return bad_input("calibration: " + *why);
  }
  const int method = pixels.size() >= kMinRansacPoints ? cv::RANSAC : 0;
  cv::Mat h = cv::findHomography(pixels, floor_points, method, kRansacThresholdM);
  if (h.empty()) {
    return bad_input("calibration: cv::findHomography found no homography for these " +
                     std::to_string(pixels.size()) + " points (degenerate configuration)");
  }
  return from_homography(cv::Matx33d(h), image_size, std::move(lens), geometry);
}

cv::Point2f Calibration::image_to_floor(cv::Point2f pixel, float height_m) const {
  cv::Point2d p(pixel.x, pixel.y);
  if (lens_) p = undistort({p}, *lens_)[0];
  cv::Point2d q = apply(image_to_floor_, p);
  const double cam = geometry_.height_m;
  if (cam > 0 && height_m != 0) {
    if (!(height_m < cam)) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      return {nan, nan};  // at or above the camera: no floor point
    }
    q = geometry_.nadir + (q - geometry_.nadir) * ((cam - height_m) / cam);
  }
  return {static_cast<float>(q.x), static_cast<float>(q.y)};
}

cv::Point2f Calibration::floor_to_image(cv::Point2f floor, float height_m) const {
  cv::Point2d q(floor.x, floor.y);
  const double cam = geometry_.height_m;
  if (cam > 0 && height_m != 0) {
    if (!(height_m < cam)) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      return {nan, nan};  // at or above the camera: not in view
    }
    q = geometry_.nadir + (q - geometry_.nadir) * (cam / (cam - height_m));
  }
  cv::Point2d p = apply(floor_to_image_, q);
  if (lens_ && finite(p)) p = distort(p, *lens_);
  return {static_cast<float>(p.x), static_cast<float>(p.y)};
}

double Calibration::pixels_per_metre(cv::Point2f floor, float height_m) const {
  // Central differences of floor -> image (lens included) over +-1 cm, at that height.
  constexpr float h = 0.01f;
  const cv::Point2f dx = floor_to_image(floor + cv::Point2f(h, 0), height_m) -
                         floor_to_image(floor - cv::Point2f(h, 0), height_m);
  const cv::Point2f dy = floor_to_image(floor + cv::Point2f(0, h), height_m) -
                         floor_to_image(floor - cv::Point2f(0, h), height_m);
  const double det =
      (static_cast<double>(dx.x) * dy.y - static_cast<double>(dx.y) * dy.x) / (4.0 * h * h);
  return std::sqrt(std::abs(det));
}

double Calibration::floor_rms_error(const std::vector<cv::Point2d>& image_points,
                                    const std::vector<cv::Point2d>& floor_points) const {
  if (image_points.size() != floor_points.size() || image_points.empty()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double sq = 0;
  for (size_t i = 0; i < image_points.size(); ++i) {
    const cv::Point2f f = image_to_floor(cv::Point2f(image_points[i]));
    const cv::Point2d d = cv::Point2d(f.x, f.y) - floor_points[i];
    sq += d.dot(d);
  }
  return std::sqrt(sq / static_cast<double>(image_points.size()));
}

Result<Calibration> Calibration::load(const std::filesystem::path& file) {
  const FileContext ctx{file.string()};
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    return Error{ErrorCode::NotFound, "camera file " + ctx.file + ": no such file"};
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{ErrorCode::Io, "camera file " + ctx.file + ": cannot be read"};
  json root;
  try {
    root = json::parse(in);
  } catch (const json::exception& e) {
    return bad_input("camera file " + ctx.file + ": not valid JSON: " + e.what());
  }
  if (!root.is_object()) return bad_input("camera file " + ctx.file + ": expected a JSON object");
  if (auto e = reject_unknown(
          ctx, root, "",
          {"image_size", "homography", "points", "lens", "camera_height_m", "nadir"})) {
    return *e;
  }

  if (!root.contains("image_size")) return ctx.error("image_size", "missing (expected [w, h])");
  double size[2];
  if (auto e = read_numbers(ctx, root["image_size"], "image_size", 2, size)) return *e;
  if (size[0] < 1 || size[1] < 1 || size[0] != std::floor(size[0]) ||
      size[1] != std::floor(size[1]) || size[0] > 1e6 || size[1] > 1e6) {
    return ctx.error("image_size", "expected two positive whole numbers of pixels");
  }
  const cv::Size image_size(static_cast<int>(size[0]), static_cast<int>(size[1]));

  std::optional<LensModel> lens;
  if (root.contains("lens")) {
    const json& l = root["lens"];
    if (!l.is_object()) return ctx.error("lens", "expected an object {model, K, D}");
    if (auto e = reject_unknown(ctx, l, "lens.", {"model", "K", "D"})) return *e;
    if (!l.contains("model")) return ctx.error("lens.model", "missing (expected \"fisheye\")");
    if (!l["model"].is_string() || l["model"].get<std::string>() != "fisheye") {
      return ctx.error("lens.model", "unsupported lens model (only \"fisheye\")");
    }
    if (!l.contains("K")) return ctx.error("lens.K", "missing (9 numbers, row-major)");
    if (!l.contains("D")) return ctx.error("lens.D", "missing (4 numbers k1..k4)");
    LensModel m;
    if (auto e = read_numbers(ctx, l["K"], "lens.K", 9, m.K.val)) return *e;
    if (auto e = read_numbers(ctx, l["D"], "lens.D", 4, m.D.val)) return *e;
    if (auto why = check_lens(m)) return ctx.error("lens", *why);
    lens = m;
  }

  CameraGeometry geometry;
  if (root.contains("camera_height_m")) {
    if (auto e = read_number(ctx, root["camera_height_m"], "camera_height_m", geometry.height_m)) {
      return *e;
    }
    if (geometry.height_m < 0) return ctx.error("camera_height_m", "must be >= 0");
    if (geometry.height_m > 0 && geometry.height_m < 2.0) {
      return ctx.error("camera_height_m",
                       "must be at least 2 m (0: unknown): a camera lower than a person's head "
                       "cannot see over people");
    }
  }
  if (root.contains("nadir")) {
    double n[2];
    if (auto e = read_numbers(ctx, root["nadir"], "nadir", 2, n)) return *e;
    geometry.nadir = {n[0], n[1]};
  }

  const bool has_h = root.contains("homography");
  const bool has_p = root.contains("points");
  if (has_h == has_p) {
    return ctx.error("homography", has_h ? "give either 'homography' or 'points', not both"
                                         : "missing (give 'homography' (3 rows of 3) or 'points')");
  }
  if (has_h) {
    const json& h = root["homography"];
    if (!h.is_array() || h.size() != 3) {
      return ctx.error("homography", "expected 3 rows of 3 numbers (image -> floor)");
    }
    cv::Matx33d m;
    for (int r = 0; r < 3; ++r) {
      if (auto e =
              read_numbers(ctx, h[r], "homography[" + std::to_string(r) + "]", 3, m.val + 3 * r)) {
        return *e;
      }
    }
    auto c = from_homography(m, image_size, lens, geometry);
    if (!c) return ctx.error("homography", c.error().message);
    return c;
  }
  const json& pts = root["points"];
  if (!pts.is_array()) return ctx.error("points", "expected an array of {image, floor} objects");
  std::vector<cv::Point2d> image_points, floor_points;
  for (size_t i = 0; i < pts.size(); ++i) {
    const std::string where = "points[" + std::to_string(i) + "]";
    if (!pts[i].is_object()) return ctx.error(where, "expected an object {image, floor}");
    if (auto e = reject_unknown(ctx, pts[i], where + ".", {"image", "floor"})) return *e;
    if (!pts[i].contains("image")) return ctx.error(where + ".image", "missing ([x, y] pixels)");
    if (!pts[i].contains("floor")) return ctx.error(where + ".floor", "missing ([X, Y] metres)");
    double a[2], b[2];
    if (auto e = read_numbers(ctx, pts[i]["image"], where + ".image", 2, a)) return *e;
    if (auto e = read_numbers(ctx, pts[i]["floor"], where + ".floor", 2, b)) return *e;
    image_points.emplace_back(a[0], a[1]);
    floor_points.emplace_back(b[0], b[1]);
  }
  auto c = from_points(image_points, floor_points, image_size, lens, geometry);
  if (!c) return ctx.error("points", c.error().message);
  return c;
}

Status Calibration::save(const std::filesystem::path& file) const {
  json root;
  root["image_size"] = {image_size_.width, image_size_.height};
  json rows = json::array();
  for (int r = 0; r < 3; ++r) {
    rows.push_back({image_to_floor_(r, 0), image_to_floor_(r, 1), image_to_floor_(r, 2)});
  }
  root["homography"] = rows;
  if (lens_) {
    root["lens"] = {{"model", "fisheye"},
                    {"K", std::vector<double>(lens_->K.val, lens_->K.val + 9)},
                    {"D", std::vector<double>(lens_->D.val, lens_->D.val + 4)}};
  }
  if (geometry_.height_m > 0) {
    root["camera_height_m"] = geometry_.height_m;
    root["nadir"] = {geometry_.nadir.x, geometry_.nadir.y};
  }
  // Written beside the target and renamed over it, so a reader never sees half a file.
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Error{ErrorCode::Io, "camera file " + file.string() + ": cannot be written"};
    out << root.dump(2) << "\n";
    out.flush();
    if (!out) return Error{ErrorCode::Io, "camera file " + file.string() + ": write failed"};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Error{ErrorCode::Io, "camera file " + file.string() + ": " + ec.message()};
  }
  return Ok{};
}

}  // namespace throng::vision
