// throng-calibrate: computes or checks a camera file (image -> floor homography, optional
// fisheye lens and camera height) from point correspondences.
//
//   throng-calibrate --size 640x480 --image-points "x,y;x,y;..." --floor-points "X,Y;..."
//                    [--camera-height M --nadir X,Y]
//                    [--fisheye-k fx,fy,cx,cy --fisheye-d k1,k2,k3,k4] --out cam.json
//   throng-calibrate --check cam.json [--image-points ... --floor-points ...]
//   throng-calibrate --image frame.png --window --floor-points "X,Y;..." --out cam.json
//   throng-calibrate --from-video SRC --person-height 1.7 [--fov DEG] --out cam.json
//
// --from-video fits an upright camera to the people walking in the footage (size_model.hpp):
// no points needed; the floor's scale comes from the people's mean height (--person-height)
// and their shoulder width or the lens's horizontal field of view (--fov). The floor's origin
// is the point under the camera, y pointing away from it along the view.
//
// Prints the fit's RMS error on the floor (metres) and each point's residual; --json prints
// one JSON object instead. With --window the image points are clicked, in the order of the
// floor points, in an OpenCV window (a display is needed).
//
// Exit codes: 0 ok, 2 bad input (malformed option or point list, unreadable or broken file,
// no display for --window), 3 degenerate points (collinear, repeated: no homography), 4 no camera
// fits the footage (too few isolated walkers, a rolled camera: the message says which).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/calibration_points.hpp"
#include "throng/vision/size_from_video.hpp"

namespace {

namespace tv = throng::vision;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kExitDegenerate = 3;
constexpr int kExitNoFit = 4;

struct Failure {
  int code;
  std::string message;
};

std::string trim(std::string s) {
  const auto a = s.find_first_not_of(" \t\n");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t\n");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(s);
  while (std::getline(in, item, sep)) out.push_back(item);
  return out;
}

std::optional<double> number(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// "a,b,c" -> exactly n numbers.
std::optional<Failure> numbers(const std::string& option, const std::string& text, size_t n,
                               std::vector<double>& out) {
  out.clear();
  for (const auto& part : split(text, ',')) {
    auto v = number(part);
    if (!v) {
      return Failure{kExitBadInput, option + ": '" + trim(part) + "' is not a finite number"};
    }
    out.push_back(*v);
  }
  if (out.size() != n) {
    return Failure{kExitBadInput, option + ": expected " + std::to_string(n) +
                                      " comma-separated numbers, got " +
                                      std::to_string(out.size())};
  }
  return std::nullopt;
}

// "x,y;x,y;..." (a trailing ';' and spaces allowed).
std::optional<Failure> point_list(const std::string& option, const std::string& text,
                                  std::vector<cv::Point2d>& out) {
  out.clear();
  int k = 0;
  for (const auto& item : split(text, ';')) {
    ++k;
    if (trim(item).empty()) continue;
    std::vector<double> xy;
    if (auto f = numbers(option + " point " + std::to_string(k), item, 2, xy)) return f;
    out.emplace_back(xy[0], xy[1]);
  }
  if (out.empty()) return Failure{kExitBadInput, option + ": no points"};
  return std::nullopt;
}

std::optional<Failure> parse_size(const std::string& text, cv::Size& size) {
  const auto x = text.find_first_of("xX");
  auto w = x == std::string::npos ? std::nullopt : number(text.substr(0, x));
  auto h = x == std::string::npos ? std::nullopt : number(text.substr(x + 1));
  if (!w || !h || *w < 1 || *h < 1 || *w != std::floor(*w) || *h != std::floor(*h) || *w > 1e6 ||
      *h > 1e6) {
    return Failure{kExitBadInput,
                   "--size: expected WIDTHxHEIGHT in whole pixels, got '" + text + "'"};
  }
  size = {static_cast<int>(*w), static_cast<int>(*h)};
  return std::nullopt;
}

bool have_display() {
#if defined(__APPLE__) || defined(_WIN32)
  return true;
#else
  const char* x = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  return (x && *x) || (w && *w);
#endif
}

struct ClickState {
  std::vector<cv::Point2d> points;
};

void on_mouse(int event, int x, int y, int /*flags*/, void* user) {
  auto* s = static_cast<ClickState*>(user);
  if (event == cv::EVENT_LBUTTONDOWN) s->points.emplace_back(x, y);
  if (event == cv::EVENT_RBUTTONDOWN && !s->points.empty()) s->points.pop_back();
}

// Lets the user click one image point per floor point. Left click: add, right click: undo,
// Enter: done (once every point is given), Esc: abort.
std::optional<Failure> click_points(const cv::Mat& image, const std::vector<cv::Point2d>& floor,
                                    std::vector<cv::Point2d>& clicked) {
  if (!have_display()) {
    return Failure{kExitBadInput,
                   "--window needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); give "
                   "the image points with --image-points instead"};
  }
  const std::string name = "throng-calibrate";
  spdlog::info("click the {} image points in the order of the floor points; Enter when done",
               floor.size());
  ClickState state;
  try {
    cv::namedWindow(name, cv::WINDOW_AUTOSIZE);
    cv::setMouseCallback(name, on_mouse, &state);
    for (;;) {
      cv::Mat view = image.clone();
      for (size_t i = 0; i < state.points.size(); ++i) {
        const cv::Point p(static_cast<int>(std::lround(state.points[i].x)),
                          static_cast<int>(std::lround(state.points[i].y)));
        cv::drawMarker(view, p, {0, 255, 255}, cv::MARKER_CROSS, 14, 2);
        cv::putText(view, std::to_string(i + 1), p + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX,
                    0.5, {0, 255, 255}, 1, cv::LINE_AA);
      }
      std::string prompt;
      if (state.points.size() < floor.size()) {
        const auto& f = floor[state.points.size()];
        std::ostringstream s;
        s << "click point " << state.points.size() + 1 << "/" << floor.size() << ": floor (" << f.x
          << ", " << f.y << ") m   [right click: undo, Esc: abort]";
        prompt = s.str();
      } else {
        prompt = "all points given: Enter to fit, right click to undo, Esc to abort";
      }
      cv::putText(view, prompt, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 3, cv::LINE_AA);
      cv::putText(view, prompt, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                  cv::LINE_AA);
      cv::imshow(name, view);
      const int key = cv::waitKey(30);
      if (key == 27) {
        cv::destroyWindow(name);
        return Failure{kExitBadInput, "--window: aborted (Esc)"};
      }
      if ((key == 13 || key == 10) && state.points.size() >= floor.size()) break;
      if (state.points.size() > floor.size()) state.points.resize(floor.size());
    }
    cv::destroyWindow(name);
  } catch (const cv::Exception& e) {
    return Failure{kExitBadInput,
                   std::string("--window: OpenCV cannot open a window: ") + e.what()};
  }
  clicked = state.points;
  return std::nullopt;
}

void report(const tv::Calibration& calib, const std::vector<cv::Point2d>& image_points,
            const std::vector<cv::Point2d>& floor_points, bool as_json, const std::string& out) {
  const cv::Size size = calib.image_size();
  const cv::Point2f centre_floor = calib.image_to_floor(
      {static_cast<float>(size.width) / 2, static_cast<float>(size.height) / 2});
  const double ppm = calib.pixels_per_metre(centre_floor);
  std::vector<double> residuals;
  std::vector<cv::Point2f> mapped;
  for (size_t i = 0; i < image_points.size(); ++i) {
    mapped.push_back(calib.image_to_floor(cv::Point2f(image_points[i])));
    residuals.push_back(
        std::hypot(mapped.back().x - floor_points[i].x, mapped.back().y - floor_points[i].y));
  }
  const double rms = image_points.empty() ? 0.0 : calib.floor_rms_error(image_points, floor_points);
  if (as_json) {
    nlohmann::json j;
    j["image_size"] = {size.width, size.height};
    j["points"] = image_points.size();
    j["rms_error_m"] = rms;
    j["residuals_m"] = residuals;
    j["pixels_per_metre_at_centre"] = ppm;
    if (!out.empty()) j["out"] = out;
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("image %dx%d, %.1f px/m at the image centre (floor %.3f, %.3f)\n", size.width,
              size.height, ppm, static_cast<double>(centre_floor.x),
              static_cast<double>(centre_floor.y));
  if (!image_points.empty()) {
    std::printf("RMS error %.4f m over %zu points\n", rms, image_points.size());
    std::printf(
        "  #      image x      image y      floor X      floor Y     mapped X     mapped Y"
        "   error (m)\n");
    for (size_t i = 0; i < image_points.size(); ++i) {
      std::printf("%3zu %12.2f %12.2f %12.4f %12.4f %12.4f %12.4f %11.4f\n", i + 1,
                  image_points[i].x, image_points[i].y, floor_points[i].x, floor_points[i].y,
                  static_cast<double>(mapped[i].x), static_cast<double>(mapped[i].y), residuals[i]);
    }
  }
  if (!out.empty()) std::printf("wrote %s\n", out.c_str());
}

// How far the fit's camera is from the true one, where the source has one.
struct TruthGap {
  double nadir_px = 0;      // between the images of the points under the two cameras
  double height_ratio = 0;  // fitted / true camera height
};
std::optional<TruthGap> truth_gap(const tv::VideoSizeFit& v) {
  if (!v.truth || !(v.truth->geometry().height_m > 0)) return std::nullopt;
  const cv::Point2d n = v.truth->geometry().nadir;
  const cv::Point2d true_nadir(v.truth->floor_to_image(cv::Point2f(n)));
  return TruthGap{cv::norm(true_nadir - v.fit.nadir_px),
                  v.fit.camera_height_m / v.truth->geometry().height_m};
}

int from_video(const tv::VideoSizeFitOptions& options, const std::string& out, bool as_json);

int fail(const Failure& f) {
  std::fprintf(stderr, "throng-calibrate: %s\n", f.message.c_str());
  return f.code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"throng-calibrate: compute or check a camera file (image -> floor homography)"};
  std::string size_text, image_points_text, floor_points_text, nadir_text, fk_text, fd_text;
  std::string out, check, image_file, from_video_src, vision_config;
  double camera_height = 0, person_height = 1.7, fov = 0;
  int64_t video_frames = 900;
  int train_frames = 100;
  bool window = false, as_json = false;
  app.add_option("--size", size_text, "image size WIDTHxHEIGHT (pixels)");
  app.add_option("--image-points", image_points_text, "image points \"x,y;x,y;...\" (pixels)");
  app.add_option("--floor-points", floor_points_text, "floor points \"X,Y;X,Y;...\" (metres)");
  app.add_option("--camera-height", camera_height, "camera height above the floor (metres)");
  app.add_option("--nadir", nadir_text, "floor point under the camera \"X,Y\" (metres)");
  app.add_option("--fisheye-k", fk_text, "fisheye camera matrix \"fx,fy,cx,cy\" (pixels)");
  app.add_option("--fisheye-d", fd_text, "fisheye distortion \"k1,k2,k3,k4\"");
  app.add_option("--out", out, "camera file to write (JSON)");
  app.add_option("--check", check, "camera file to check against the points (or summarise)");
  app.add_option("--image", image_file, "an image from the camera (its size; --window shows it)");
  app.add_flag("--window", window, "click the image points in a window (needs --image)");
  app.add_flag("--json", as_json, "print one JSON object instead of text");
  app.add_option("--from-video", from_video_src,
                 "fit the camera to the people walking in this source (a source URI)");
  app.add_option("--person-height", person_height,
                 "--from-video: the people's mean height, metres (sets the floor's scale)")
      ->capture_default_str();
  app.add_option("--fov", fov, "--from-video: the lens's horizontal field of view, degrees");
  app.add_option("--frames", video_frames, "--from-video: read at most this many frames")
      ->capture_default_str();
  app.add_option("--train", train_frames,
                 "--from-video: background training frames (fewer on a shorter clip)")
      ->capture_default_str();
  app.add_option("--vision-config", vision_config, "--from-video: a vision configuration JSON");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  if (!from_video_src.empty()) {
    if (!check.empty() || window || !image_points_text.empty() || !floor_points_text.empty()) {
      return fail({kExitBadInput,
                   "--from-video needs no points: do not combine it with --check, --window, "
                   "--image-points or --floor-points"});
    }
    tv::VideoSizeFitOptions options;
    options.source = from_video_src;
    options.max_frames = video_frames;
    options.training_frames = train_frames;
    if (!vision_config.empty()) {
      auto config = tv::load_vision_config(vision_config);
      if (!config) return fail({kExitBadInput, config.error().message});
      options.config = std::move(*config);
    }
    // The flags win over the config's size_model section only where given.
    if (app.count("--person-height") > 0)
      options.config.size_model.person_height_m = static_cast<float>(person_height);
    if (app.count("--fov") > 0) options.config.size_model.fov_deg = static_cast<float>(fov);
    if (tv::Status ok = tv::validate_size_model_params(options.config.size_model); !ok) {
      return fail({kExitBadInput, "--person-height / --fov: " + ok.error().message});
    }
    if (video_frames < 1 || train_frames < 1) {
      return fail({kExitBadInput, "--frames and --train must be at least 1"});
    }
    return from_video(options, out, as_json);
  }

  std::vector<cv::Point2d> image_points, floor_points;
  if (!floor_points_text.empty()) {
    if (auto f = point_list("--floor-points", floor_points_text, floor_points)) return fail(*f);
  }
  if (!image_points_text.empty()) {
    if (auto f = point_list("--image-points", image_points_text, image_points)) return fail(*f);
  }

  // --check: an existing file against the points (if any).
  if (!check.empty()) {
    if (!out.empty() || window) {
      return fail({kExitBadInput, "--check cannot be combined with --out or --window"});
    }
    auto calib = tv::Calibration::load(check);
    if (!calib) return fail({kExitBadInput, calib.error().message});
    if (image_points.size() != floor_points.size()) {
      return fail({kExitBadInput, std::to_string(image_points.size()) + " image points but " +
                                      std::to_string(floor_points.size()) + " floor points"});
    }
    report(*calib, image_points, floor_points, as_json, "");
    return kExitOk;
  }

  cv::Size size;
  cv::Mat image;
  if (!image_file.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(image_file, ec)) {
      return fail({kExitBadInput, "--image: no such file " + image_file});
    }
    image = cv::imread(image_file, cv::IMREAD_COLOR);
    if (image.empty()) return fail({kExitBadInput, "--image: cannot read " + image_file});
    size = image.size();
  }
  if (!size_text.empty()) {
    cv::Size given;
    if (auto f = parse_size(size_text, given)) return fail(*f);
    if (!image.empty() && given != size) {
      return fail({kExitBadInput, "--size " + size_text + " differs from the image's " +
                                      std::to_string(size.width) + "x" +
                                      std::to_string(size.height)});
    }
    size = given;
  }
  if (size.area() == 0) return fail({kExitBadInput, "give --size WIDTHxHEIGHT or --image FILE"});
  if (floor_points.empty()) return fail({kExitBadInput, "give --floor-points"});

  if (window) {
    if (image.empty()) return fail({kExitBadInput, "--window needs --image FILE"});
    if (!image_points.empty()) {
      return fail({kExitBadInput, "--window clicks the image points: do not give --image-points"});
    }
    if (auto f = click_points(image, floor_points, image_points)) return fail(*f);
  } else if (image_points.empty()) {
    return fail({kExitBadInput, "give --image-points (or --image FILE --window to click them)"});
  }
  if (image_points.size() != floor_points.size()) {
    return fail({kExitBadInput, std::to_string(image_points.size()) + " image points but " +
                                    std::to_string(floor_points.size()) + " floor points"});
  }
  if (image_points.size() < tv::kMinHomographyPoints) {
    return fail({kExitBadInput, "a homography needs at least 4 point pairs, got " +
                                    std::to_string(image_points.size())});
  }

  std::optional<tv::LensModel> lens;
  if (!fk_text.empty() || !fd_text.empty()) {
    if (fk_text.empty() || fd_text.empty()) {
      return fail({kExitBadInput, "give both --fisheye-k and --fisheye-d"});
    }
    std::vector<double> k, d;
    if (auto f = numbers("--fisheye-k", fk_text, 4, k)) return fail(*f);
    if (auto f = numbers("--fisheye-d", fd_text, 4, d)) return fail(*f);
    if (!(k[0] > 0) || !(k[1] > 0)) return fail({kExitBadInput, "--fisheye-k: fx, fy must be > 0"});
    tv::LensModel m;
    m.K = cv::Matx33d(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
    m.D = cv::Vec4d(d[0], d[1], d[2], d[3]);
    lens = m;
  }
  tv::CameraGeometry geometry;
  if (!std::isfinite(camera_height) || camera_height < 0) {
    return fail({kExitBadInput, "--camera-height must be finite and >= 0"});
  }
  geometry.height_m = camera_height;
  if (!nadir_text.empty()) {
    std::vector<double> n;
    if (auto f = numbers("--nadir", nadir_text, 2, n)) return fail(*f);
    geometry.nadir = {n[0], n[1]};
  }

  // Degenerate configurations are told apart from malformed input (exit 3): the same check
  // from_points makes, on the points as the homography sees them (undistorted).
  std::vector<cv::Point2d> ideal = image_points;
  if (lens) {
    cv::fisheye::undistortPoints(image_points, ideal, lens->K, lens->D, cv::noArray(), lens->K);
  }
  if (auto why = tv::degenerate_points_reason(ideal, floor_points)) {
    return fail({kExitDegenerate, "degenerate points: " + *why});
  }
  auto calib = tv::Calibration::from_points(image_points, floor_points, size, lens, geometry);
  if (!calib) {
    // Points that pass the check but still give no usable homography (cv::findHomography finds
    // none, or only a singular one) are degenerate too; anything else is bad input.
    const std::string& m = calib.error().message;
    const bool degenerate = m.find("homography") != std::string::npos;
    return fail({degenerate ? kExitDegenerate : kExitBadInput, m});
  }
  if (!out.empty()) {
    auto st = calib->save(out);
    if (!st) return fail({kExitBadInput, st.error().message});
  }
  report(*calib, image_points, floor_points, as_json, out);
  return kExitOk;
}

namespace {

int from_video(const tv::VideoSizeFitOptions& options, const std::string& out, bool as_json) {
  auto result = tv::fit_size_model_from_video(options);
  if (!result) {
    const tv::Error& e = result.error();
    // Footage that shows no usable camera is told apart from a source that cannot be read.
    const bool no_fit =
        e.code == tv::ErrorCode::BadInput && e.message.find("isolated people") != std::string::npos;
    return fail(
        {no_fit ? kExitNoFit : kExitBadInput, "cannot calibrate from the footage: " + e.message});
  }
  const tv::SizeFit& f = result->fit;
  if (!out.empty()) {
    auto st = f.calibration.save(out);
    if (!st) return fail({kExitBadInput, st.error().message});
  }
  const auto gap = truth_gap(*result);
  if (as_json) {
    nlohmann::json j;
    j["source"] = result->uri;
    j["image_size"] = {result->image.width, result->image.height};
    j["frames"] = result->frames;
    j["observations"] = f.observations;
    j["inlier_share"] = f.inlier_share;
    j["median_error"] = f.median_error;
    j["camera_height_m"] = f.camera_height_m;
    j["tilt_deg"] = f.tilt_deg;
    j["focal_px"] = f.focal_px;
    j["nadir_px"] = {f.nadir_px.x, f.nadir_px.y};
    if (gap) {
      j["truth"] = {{"camera_height_m", result->truth->geometry().height_m},
                    {"nadir_error_px", gap->nadir_px},
                    {"nadir_error_fraction", gap->nadir_px / result->image.width},
                    {"height_ratio", gap->height_ratio}};
    }
    if (!out.empty()) j["out"] = out;
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf(
      "%s: %lld frames, %d isolated people, %.0f %% agree (median error %.1f %% of a "
      "body length)\n",
      result->uri.c_str(), static_cast<long long>(result->frames), f.observations,
      100 * f.inlier_share, 100 * f.median_error);
  std::printf(
      "camera %.2f m above the floor, tilted %.1f deg from straight down, focal %.0f px, "
      "nadir imaged at (%.0f, %.0f) px\n",
      f.camera_height_m, f.tilt_deg, f.focal_px, f.nadir_px.x, f.nadir_px.y);
  if (gap) {
    std::printf(
        "true camera %.2f m high: height %+.1f %%, nadir %.1f px off (%.2f %% of the "
        "width)\n",
        result->truth->geometry().height_m, 100 * (gap->height_ratio - 1), gap->nadir_px,
        100 * gap->nadir_px / result->image.width);
  }
  if (f.inlier_share < 0.5) {
    std::printf(
        "warning: under half of the people agree with the camera; check the result on "
        "the image (throng-eval --render)\n");
  }
  if (!out.empty()) std::printf("wrote %s\n", out.c_str());
  return kExitOk;
}

}  // namespace
