// Training patches of the head-and-shoulders detector (head_patches.hpp): one small scene per
// sample, rendered with the synthetic camera's renderer (synthetic_internal.hpp) on a crop of a
// full overhead pinhole camera, then read into the canonical frame with canonical_transform.
//
// Per sample: people / objects on the floor (floor coordinates) -> the image point the window
// is centred on, with a provisional crop -> the crop shifted so that point is at the canvas
// centre, and its calibration -> floor, marks, shadows, bodies (depth buffer) -> grey, blur,
// gain and gradient, sensor noise -> warpAffine into kPatchSide x kPatchSide.

#include "throng/vision/head_patches.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "synthetic_internal.hpp"

namespace throng::vision {
namespace {

using synth::Camera;
using synth::Canvas;
using synth::Ellipsoid;
using synth::Light;
using synth::Part;
using synth::Person;
using synth::Rng;

constexpr uint64_t kPositiveStream = 0x5051ULL << 32;
constexpr uint64_t kNegativeStream = 0x4E45ULL << 32;
constexpr double kCentre = kPatchSide * 0.5;           // canonical patch centre (20, 20)
constexpr double kHeadExclusion = 0.45 * kSlbpWindow;  // canonical px from the centre
constexpr double kNominalShoulder = 0.45;              // metres, for the focal length

float finite_or(float v, float fallback) {
  return std::isfinite(v) ? v : fallback;
}

cv::Vec3f random_colour(Rng& rng) {
  return {static_cast<float>(rng.uniform(20, 235)), static_cast<float>(rng.uniform(20, 235)),
          static_cast<float>(rng.uniform(20, 235))};
}

cv::Vec3f dark_colour(Rng& rng) {
  const double base = rng.uniform(12, 60);
  return {static_cast<float>(base * rng.uniform(0.8, 1.2)),
          static_cast<float>(base * rng.uniform(0.8, 1.2)),
          static_cast<float>(base * rng.uniform(0.8, 1.3))};
}

cv::Point2d rotate(cv::Point2d v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

Light random_light(Rng& rng, double min_elev_deg, double max_elev_deg) {
  const double az = rng.uniform(0, 2 * M_PI);
  const double el = rng.uniform(min_elev_deg, max_elev_deg) * M_PI / 180;
  Light l;
  l.to_light = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  const double cot = std::cos(el) / std::sin(el);
  l.shadow = {-std::cos(az) * cot, -std::sin(az) * cot};
  l.ambient = rng.uniform(0.4, 0.6);
  l.diffuse = rng.uniform(0.4, 0.65);
  return l;
}

Person random_person(Rng& rng, cv::Point2d pos, double heading) {
  Person p;
  p.look = synth::random_appearance(rng);
  p.pos = pos;
  p.heading = heading;
  p.speed = rng.chance(0.25) ? 0.0 : rng.uniform(0.5, 1.7);
  p.phase = rng.uniform(0, 2 * M_PI);
  return p;
}

// One sample's scene.
struct Scene {
  Camera cam;
  Calibration calib;
  Light light;
  double shadow = 0;
  std::vector<Person> people;
  std::vector<bool> show_body;     // per person (its shadow is drawn either way)
  std::vector<Ellipsoid> objects;  // labels set when rendered
  int marks = 0;                   // painted marks to add to the floor
  double gain = 1, gradient = 0, gradient_angle = 0, noise = 0, blur = 0;
  cv::Point2f floor_at;  // the window's floor point
  cv::Point2d target;    // the window's centre, provisional crop's pixels
  cv::Point2d canonical_at{kCentre, kCentre};
};

Calibration calibration_of(const Camera& cam) {
  auto cal = Calibration::from_homography(cam.image_to_floor(),
                                          cv::Size(cam.width, cam.image_height), std::nullopt,
                                          CameraGeometry{cam.height, cv::Point2d(cam.cx, cam.cy)});
  return cal ? std::move(*cal) : Calibration{};
}

// The camera: height 3-8 m, focal length for shoulders of 25-110 px (log-uniform), canvas a
// square crop big enough for the patch whatever its rotation (half-diagonal 0.88 window).
Camera random_camera(Rng& rng, const HeadWindowParams& w) {
  Camera cam;
  cam.height = rng.uniform(3, 8);
  const double shoulder_px = 25 * std::exp(rng.uniform() * std::log(110.0 / 25));
  cam.focal = shoulder_px * (cam.height - 1.45) / kNominalShoulder;
  const double window_px = w.window_m * cam.focal / (cam.height - w.scale_height_m);
  const int side = static_cast<int>(std::ceil(1.9 * window_px)) + 8;
  cam.width = cam.image_height = side;
  cam.u0 = cam.v0 = 0;
  cam.cx = cam.cy = 0;
  return cam;
}

// A floor point whose view tilt is uniform in the segment.
cv::Point2d floor_point_at_tilt(Rng& rng, const Camera& cam, const PatchSetConfig& c) {
  const double tilt = rng.uniform(c.min_tilt_deg, c.max_tilt_deg) * M_PI / 180;
  const double r = (cam.height - c.window.scale_height_m) * std::tan(tilt);
  const double a = rng.uniform(0, 2 * M_PI);
  return {cam.cx + r * std::cos(a), cam.cy + r * std::sin(a)};
}

// The head ellipsoid's centre of a person (body_ellipsoids makes it last).
cv::Vec3d head_centre(const Person& p, const Camera& cam) {
  std::vector<Ellipsoid> prims;
  synth::body_ellipsoids(p, cam, 1, prims);
  for (auto it = prims.rbegin(); it != prims.rend(); ++it)
    if (it->part == Part::Head) return it->centre;
  return {p.pos.x, p.pos.y, p.look.height - p.look.head_len * 0.5};
}

cv::Point2d project(const Camera& cam, const cv::Vec3d& x) {
  return cam.project(x[0], x[1], x[2]);
}

// ---------------------------------------------------------------------------------------------
// Objects: assemblies of plain ellipsoids standing on the floor at O. Returns the height of
// the part the window is centred on.

Ellipsoid plain(cv::Point2d o, double ang, cv::Vec3d off, double a, double b, double c,
                cv::Vec3f colour) {
  Ellipsoid e;
  const cv::Vec3d f(std::cos(ang), std::sin(ang), 0), l(-std::sin(ang), std::cos(ang), 0);
  e.centre = cv::Vec3d(o.x, o.y, 0) + f * off[0] + l * off[1] + cv::Vec3d(0, 0, off[2]);
  e.axis[0] = f;
  e.axis[1] = l;
  e.axis[2] = {0, 0, 1};
  e.semi[0] = a, e.semi[1] = b, e.semi[2] = c;
  e.colour = e.colour2 = e.colour3 = colour;
  e.part = Part::Plain;
  return e;
}

double add_object(Rng& rng, cv::Point2d o, std::vector<Ellipsoid>& out) {
  const double ang = rng.uniform(0, 2 * M_PI);
  const bool dark = rng.chance(0.45);
  const cv::Vec3f colour = dark ? dark_colour(rng) : random_colour(rng);
  const auto put = [&](cv::Vec3d off, double a, double b, double c, cv::Vec3f col) {
    out.push_back(plain(o, ang, off, a, b, c, col));
  };
  switch (rng.below(10)) {
    case 0: {  // a ball, on the floor or on a stand / box
      const double r = rng.uniform(0.08, 0.16);
      double z = r;
      if (rng.chance(0.4)) {
        const double top = rng.uniform(0.1, 1.0);
        put({0, 0, top * 0.5}, rng.uniform(0.15, 0.3), rng.uniform(0.15, 0.3), top * 0.5,
            random_colour(rng));
        z = top + r * 0.95;
      }
      put({0, 0, z}, r, r, r, colour);
      return z;
    }
    case 1: {  // a round bag with a strap
      const double a = rng.uniform(0.16, 0.3), b = rng.uniform(0.12, 0.2),
                   c = rng.uniform(0.1, 0.2);
      put({0, 0, c}, a, b, c, colour);
      put({0, 0, 2 * c}, a * 0.6, 0.015, 0.06, dark_colour(rng));
      return c;
    }
    case 2: {  // a helmet or hat on the floor (or on a stool)
      const double r = rng.uniform(0.11, 0.15);
      const double base = rng.chance(0.3) ? rng.uniform(0.4, 0.7) : 0.0;
      if (base > 0) put({0, 0, base * 0.5}, 0.17, 0.17, base * 0.5, random_colour(rng));
      put({0, 0, base + 0.02}, r * 1.25, r * 1.15, 0.02, colour);
      put({0, 0, base + r * 0.75}, r, r * 0.9, r * 0.75, colour);
      return base + r * 0.75;
    }
    case 3: {  // a suitcase, its handle sometimes pulled out
      const double a = rng.uniform(0.2, 0.3), b = rng.uniform(0.1, 0.14),
                   c = rng.uniform(0.25, 0.35);
      put({0, 0, c}, a, b, c, colour);
      if (rng.chance(0.5)) {
        put({0, 0, 2 * c + 0.2}, 0.015, 0.015, 0.2, cv::Vec3f(40, 40, 45));
        put({0, 0, 2 * c + 0.42}, 0.02, 0.07, 0.02, cv::Vec3f(30, 30, 32));
      } else {
        put({0, 0, 2 * c + 0.02}, 0.05, 0.015, 0.02, cv::Vec3f(30, 30, 32));
      }
      return c;
    }
    case 4: {  // a cardboard box, sometimes two stacked
      const cv::Vec3f card(static_cast<float>(rng.uniform(55, 95)),
                           static_cast<float>(rng.uniform(105, 145)),
                           static_cast<float>(rng.uniform(145, 195)));
      const cv::Vec3f col = rng.chance(0.7) ? card : colour;
      const double a = rng.uniform(0.15, 0.35), b = rng.uniform(0.15, 0.3),
                   h = rng.uniform(0.2, 0.5);
      put({0, 0, h * 0.5}, a, b, h * 0.5, col);
      put({0, 0, h * 0.82}, a * 0.97, b * 0.97, 0.04, col);
      double top = h;
      if (rng.chance(0.3)) {
        const double h2 = rng.uniform(0.15, 0.35);
        put({rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), h + h2 * 0.5}, a * 0.8, b * 0.8,
            h2 * 0.5, col * 0.9f);
        top += h2;
      }
      return top * 0.6;
    }
    case 5: {  // a chair
      const cv::Vec3f frame = rng.chance(0.5) ? dark_colour(rng) : random_colour(rng);
      put({0, 0, 0.45}, 0.22, 0.22, 0.035, colour);
      put({-0.2, 0, 0.72}, 0.035, 0.22, 0.2, colour);
      for (int i = 0; i < 4; ++i)
        put({(i & 1) ? 0.17 : -0.17, (i & 2) ? 0.17 : -0.17, 0.22}, 0.02, 0.02, 0.22, frame);
      return 0.5;
    }
    case 6: {  // a trolley or cart
      const double z = rng.uniform(0.65, 0.85);
      const double a = rng.uniform(0.3, 0.45), b = rng.uniform(0.2, 0.28);
      put({0, 0, z}, a, b, rng.uniform(0.12, 0.2), colour);
      put({-a - 0.05, 0, z + 0.25}, 0.025, b * 1.05, 0.025, cv::Vec3f(35, 35, 38));
      put({-a, 0, z * 0.5 + 0.1}, 0.02, 0.02, z * 0.5, cv::Vec3f(120, 120, 125));
      for (int i = 0; i < 4; ++i)
        put({(i & 1) ? a * 0.8 : -a * 0.8, (i & 2) ? b : -b, 0.06}, 0.06, 0.025, 0.06,
            cv::Vec3f(25, 25, 25));
      if (rng.chance(0.5)) put({0.05, 0, z + 0.15}, a * 0.5, b * 0.6, 0.12, random_colour(rng));
      return z;
    }
    case 7: {  // a bin
      const double r = rng.uniform(0.17, 0.26), h = rng.uniform(0.3, 0.5);
      put({0, 0, h}, r, r, h, colour);
      put({0, 0, 2 * h}, r * 1.04, r * 1.04, 0.05, dark_colour(rng));
      return 2 * h * 0.8;
    }
    case 8: {  // a plant in a pot
      const double r = rng.uniform(0.14, 0.24), h = rng.uniform(0.15, 0.25);
      put({0, 0, h}, r, r, h, colour);
      const int leaves = 4 + rng.below(4);
      double zsum = 0;
      for (int i = 0; i < leaves; ++i) {
        const double z = rng.uniform(2 * h + 0.15, 2 * h + 0.8);
        const double lr = rng.uniform(0.1, 0.2);
        const cv::Vec3f green(static_cast<float>(rng.uniform(20, 70)),
                              static_cast<float>(rng.uniform(70, 150)),
                              static_cast<float>(rng.uniform(20, 70)));
        put({rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), z}, lr, lr, lr, green);
        zsum += z;
      }
      return zsum / leaves;
    }
    default: {  // a pole with a round top at about head height (a coat stand, a bollard lamp)
      const double top = rng.uniform(0.9, 1.3), r = rng.uniform(0.08, 0.13);
      put({0, 0, top * 0.5}, 0.025, 0.025, top * 0.5, cv::Vec3f(90, 90, 95));
      put({0, 0, 0.02}, 0.15, 0.15, 0.02, cv::Vec3f(60, 60, 62));
      put({0, 0, top + r * 0.8}, r, r, r, colour);
      return top + r * 0.8;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Rendering.

void add_marks(Rng& rng, int count, cv::Mat& floor) {
  const int n = floor.cols;
  const auto pt = [&] {
    return cv::Point(static_cast<int>(rng.uniform(-0.2, 1.2) * n),
                     static_cast<int>(rng.uniform(-0.2, 1.2) * n));
  };
  for (int i = 0; i < count; ++i) {
    const double pick = rng.uniform();
    cv::Vec3f c = pick < 0.3    ? cv::Vec3f(40, 195, 225)
                  : pick < 0.55 ? cv::Vec3f(225, 228, 230)
                  : pick < 0.75 ? dark_colour(rng)
                                : random_colour(rng);
    const cv::Scalar colour(c[0], c[1], c[2]);
    const int thick = std::max(1, static_cast<int>(rng.uniform(0.01, 0.06) * n));
    switch (rng.below(4)) {
      case 0:
        cv::line(floor, pt(), pt(), colour, thick, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(floor, pt(), pt(), colour, rng.chance(0.5) ? cv::FILLED : thick, cv::LINE_AA);
        break;
      case 2:
        cv::circle(floor, pt(), static_cast<int>(rng.uniform(0.03, 0.4) * n), colour,
                   rng.chance(0.5) ? cv::FILLED : thick, cv::LINE_AA);
        break;
      default: {  // a stain
        const cv::Size axes(std::max(1, static_cast<int>(rng.uniform(0.03, 0.2) * n)),
                            std::max(1, static_cast<int>(rng.uniform(0.03, 0.2) * n)));
        cv::Mat blend = floor.clone();
        cv::ellipse(blend, pt(), axes, rng.uniform(0, 180), 0, 360, colour, cv::FILLED,
                    cv::LINE_AA);
        cv::addWeighted(floor, 0.6, blend, 0.4, 0, floor);
        break;
      }
    }
  }
}

// Per-sample floor variety beyond render_floor's styles: dark, tinted or plain floors.
void vary_floor(Rng& rng, cv::Mat& floor) {
  const double v = rng.uniform();
  if (v < 0.12) {
    floor.convertTo(floor, -1, rng.uniform(0.3, 0.65));
  } else if (v < 0.22) {
    const cv::Scalar tint(rng.uniform(0.6, 1.3), rng.uniform(0.6, 1.3), rng.uniform(0.6, 1.3));
    cv::multiply(floor, tint, floor);
  } else if (v < 0.3) {
    const cv::Vec3f c = random_colour(rng);
    cv::Mat plain(floor.size(), floor.type(), cv::Scalar(c[0], c[1], c[2]));
    cv::addWeighted(floor, 0.25, plain, 0.75, 0, floor);
  }
}

// Deterministic, cheap sensor noise: the sum of four uniforms (Irwin-Hall), unit variance.
double noise_sample(Rng& rng) {
  const uint64_t x = rng.next();
  const double s = static_cast<double>(x & 0xFFFF) + static_cast<double>((x >> 16) & 0xFFFF) +
                   static_cast<double>((x >> 32) & 0xFFFF) + static_cast<double>(x >> 48);
  return (s / 65536.0 - 2.0) * 1.7320508075688772;
}

// The floor, rendered (the costly part of a sample) with the window at most kFloorWindowPx
// pixels and scaled up to the canvas: the patch reads the canvas at about 32 px per window, so
// finer floor pixels would be averaged away (or aliased) by the warp anyway.
constexpr double kFloorWindowPx = 44;

cv::Mat render_floor_fast(const Camera& cam, uint64_t seed, const HeadWindowParams& w) {
  const double window_px = w.window_m * cam.focal / (cam.height - w.scale_height_m);
  if (window_px <= kFloorWindowPx) return synth::render_floor(cam, seed);
  const int small = static_cast<int>(std::ceil(cam.width * kFloorWindowPx / window_px));
  const double r = static_cast<double>(small) / cam.width;  // what cv::resize scales by
  Camera lo = cam;
  lo.width = lo.image_height = small;
  lo.focal = cam.focal * r;
  // Pixel centres: cv::resize maps u (full) to (u + 0.5) r - 0.5 (small).
  lo.u0 = (cam.u0 + 0.5) * r - 0.5;
  lo.v0 = (cam.v0 + 0.5) * r - 0.5;
  cv::Mat full;
  cv::resize(synth::render_floor(lo, seed), full, cv::Size(cam.width, cam.image_height), 0, 0,
             cv::INTER_LINEAR);
  return full;
}

cv::Mat render(Rng& rng, Scene& s, const HeadWindowParams& window) {
  // The crop: the target at the canvas centre.
  const double mid = (s.cam.width - 1) * 0.5;
  s.cam.u0 = mid - s.target.x;
  s.cam.v0 = mid - s.target.y;
  s.calib = calibration_of(s.cam);

  cv::Mat floor = render_floor_fast(s.cam, rng.next(), window);
  vary_floor(rng, floor);
  if (s.marks > 0) add_marks(rng, s.marks, floor);

  const int n = s.cam.width;
  Canvas canvas;
  floor.copyTo(canvas.bgr);
  canvas.depth.create(n, n, CV_32FC1);
  canvas.depth.setTo(std::numeric_limits<float>::infinity());
  canvas.labels = cv::Mat::zeros(n, n, CV_16UC1);
  const size_t labels = s.people.size() + s.objects.size();
  canvas.hit_box.assign(
      labels, cv::Vec4i(std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), -1, -1));
  if (s.shadow > 0.01) {
    for (const Person& p : s.people) {
      const synth::ShadowSprite sprite = synth::make_shadow_sprite(s.cam, s.light, p.look);
      synth::draw_shadow(s.cam, sprite, p.pos, s.shadow, floor, canvas.bgr);
    }
  }
  std::vector<Ellipsoid> prims;
  for (size_t i = 0; i < s.people.size(); ++i)
    if (s.show_body[i])
      synth::body_ellipsoids(s.people[i], s.cam, static_cast<uint16_t>(i + 1), prims);
  for (size_t j = 0; j < s.objects.size(); ++j) {
    prims.push_back(s.objects[j]);
    prims.back().label = static_cast<uint16_t>(s.people.size() + j + 1);
  }
  std::vector<size_t> order(prims.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return prims[a].centre[2] < prims[b].centre[2]; });
  for (size_t k : order) synth::draw_ellipsoid(s.cam, s.light, prims[k], canvas);

  // Optics, then the sensor: blur, grey, gain with a gradient, noise, 8 bits.
  if (s.blur > 0.25) cv::GaussianBlur(canvas.bgr, canvas.bgr, cv::Size(0, 0), s.blur);
  cv::Mat grey;
  cv::cvtColor(canvas.bgr, grey, cv::COLOR_BGR2GRAY);
  const double gx = std::cos(s.gradient_angle), gy = std::sin(s.gradient_angle);
  for (int v = 0; v < n; ++v) {
    auto* row = grey.ptr<uint8_t>(v);
    const double fy = (static_cast<double>(v) / n - 0.5) * gy;
    for (int u = 0; u < n; ++u) {
      const double g = s.gain * (1 + s.gradient * ((static_cast<double>(u) / n - 0.5) * gx + fy));
      double val = row[u] * g;
      if (s.noise > 0) val += s.noise * noise_sample(rng);
      row[u] = static_cast<uint8_t>(std::clamp(val + 0.5, 0.0, 255.0));
    }
  }

  const cv::Point2f centre(static_cast<float>(mid), static_cast<float>(mid));
  const cv::Matx23d t = canonical_transform(
      s.calib, s.floor_at, centre,
      cv::Point2f(static_cast<float>(s.canonical_at.x), static_cast<float>(s.canonical_at.y)),
      window);
  cv::Mat patch;
  cv::warpAffine(grey, patch, cv::Mat(t), cv::Size(kPatchSide, kPatchSide), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  return patch;
}

// Camera, light and photometrics common to all samples.
Scene random_scene(Rng& rng, const PatchSetConfig& c) {
  Scene s;
  s.cam = random_camera(rng, c.window);
  s.light = random_light(rng, 35, 80);
  s.shadow = rng.uniform(0, 0.6);
  s.gain = rng.uniform(0.35, 1.3);
  s.gradient = rng.chance(0.6) ? rng.uniform(0, 0.4) : 0;
  s.gradient_angle = rng.uniform(0, 2 * M_PI);
  s.noise = rng.uniform(0, 8);
  s.blur = rng.chance(0.5) ? rng.uniform(0, 1.2) : 0;
  s.marks = rng.chance(0.3) ? 1 + rng.below(2) : 0;
  return s;
}

// The canonical position of image point `q` (provisional crop) for the window of scene s.
struct ProvisionalWindow {
  cv::Matx23d t;
  cv::Point2d to_canonical(cv::Point2d q) const {
    return {t(0, 0) * q.x + t(0, 1) * q.y + t(0, 2), t(1, 0) * q.x + t(1, 1) * q.y + t(1, 2)};
  }
};

ProvisionalWindow provisional(const Scene& s, const Calibration& calib, const HeadWindowParams& w) {
  return {canonical_transform(
      calib, s.floor_at,
      cv::Point2f(static_cast<float>(s.target.x), static_cast<float>(s.target.y)),
      cv::Point2f(static_cast<float>(s.canonical_at.x), static_cast<float>(s.canonical_at.y)), w)};
}

// People whose head would be in the window's middle are not drawn (their shadows are).
void hide_heads_in_window(Scene& s, const Calibration& calib, const HeadWindowParams& w,
                          size_t first) {
  const ProvisionalWindow pw = provisional(s, calib, w);
  for (size_t i = first; i < s.people.size(); ++i) {
    const cv::Point2d q = pw.to_canonical(project(s.cam, head_centre(s.people[i], s.cam)));
    if (std::hypot(q.x - kCentre, q.y - kCentre) < kHeadExclusion) s.show_body[i] = false;
  }
}

cv::Point2d jitter(Rng& rng, double px) {
  return {kCentre + rng.uniform(-px, px), kCentre + rng.uniform(-px, px)};
}

// ---------------------------------------------------------------------------------------------
// Negatives by kind. Each fills s.people / s.objects, s.target and s.floor_at with the
// provisional crop (u0 = v0 = 0).

void floor_negative(Rng& rng, Scene& s, const PatchSetConfig& c) {
  const cv::Point2d p = floor_point_at_tilt(rng, s.cam, c);
  s.floor_at = cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y));
  s.target = s.cam.project(p.x, p.y, c.window.head_height_m);
  s.marks = rng.chance(0.75) ? 1 + rng.below(3) : 0;
}

void object_negative(Rng& rng, Scene& s, const PatchSetConfig& c) {
  const cv::Point2d o = floor_point_at_tilt(rng, s.cam, c);
  const double z = add_object(rng, o, s.objects);
  if (rng.chance(0.3)) {
    const cv::Point2d off = rotate({rng.uniform(0.35, 0.8), 0}, rng.uniform(0, 2 * M_PI));
    add_object(rng, o + off, s.objects);
  }
  s.floor_at = cv::Point2f(static_cast<float>(o.x), static_cast<float>(o.y));
  s.target = s.cam.project(o.x, o.y, z);
}

void shadow_negative(Rng& rng, Scene& s, const PatchSetConfig& c) {
  s.light = random_light(rng, 20, 50);
  s.shadow = rng.uniform(0.3, 0.65);
  const cv::Point2d p = floor_point_at_tilt(rng, s.cam, c);
  const int people = rng.chance(0.35) ? 2 : 1;
  const double heading = rng.uniform(0, 2 * M_PI);
  for (int k = 0; k < people; ++k) {
    Person q = random_person(rng, {0, 0}, heading + rng.uniform(-0.4, 0.4));
    const double along = rng.uniform(0.5, 1.0) * q.look.height;
    const cv::Point2d side = rotate(s.light.shadow, M_PI / 2);
    const double sl = std::hypot(side.x, side.y);
    const double lateral = k == 0 ? rng.uniform(-0.1, 0.1) : rng.uniform(0.35, 0.7);
    q.pos = p - s.light.shadow * along + (sl > 1e-9 ? side * (lateral / sl) : cv::Point2d());
    s.people.push_back(q);
  }
  s.show_body.assign(s.people.size(), true);
  s.floor_at = cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y));
  s.target = s.cam.project(p.x, p.y, c.window.head_height_m);
}

void between_negative(Rng& rng, Scene& s, const PatchSetConfig& c) {
  const cv::Point2d m = floor_point_at_tilt(rng, s.cam, c);
  const double heading = rng.uniform(0, 2 * M_PI);
  const double d = rng.uniform(0.4, 0.7);
  // Side by side (across the heading) or one behind the other.
  const double across = rng.chance(0.65) ? M_PI / 2 : 0;
  const cv::Point2d u =
      rotate({std::cos(heading), std::sin(heading)}, across + rng.uniform(-0.3, 0.3));
  s.people.push_back(random_person(rng, m + u * (d * 0.5), heading + rng.uniform(-0.3, 0.3)));
  s.people.push_back(random_person(rng, m - u * (d * 0.5), heading + rng.uniform(-0.3, 0.3)));
  s.show_body.assign(2, true);
  const cv::Point2d h0 = project(s.cam, head_centre(s.people[0], s.cam));
  const cv::Point2d h1 = project(s.cam, head_centre(s.people[1], s.cam));
  s.floor_at = cv::Point2f(static_cast<float>(m.x), static_cast<float>(m.y));
  s.target = (h0 + h1) * 0.5;
}

void part_negative(Rng& rng, Scene& s, const PatchSetConfig& c, const Calibration& calib0) {
  const cv::Point2d q = floor_point_at_tilt(rng, s.cam, c);
  s.people.push_back(random_person(rng, q, rng.uniform(0, 2 * M_PI)));
  if (rng.chance(0.2)) {  // a neighbour, drawn unless its head is in the window
    const cv::Point2d off = rotate({rng.uniform(0.5, 0.9), 0}, rng.uniform(0, 2 * M_PI));
    s.people.push_back(random_person(rng, q + off, s.people[0].heading + rng.uniform(-0.4, 0.4)));
  }
  s.show_body.assign(s.people.size(), true);
  const Person& p = s.people[0];
  std::vector<Ellipsoid> prims;
  synth::body_ellipsoids(p, s.cam, 1, prims);
  const size_t body_parts = 14 + (p.look.backpack ? 1 : 0);  // legs, hips, chest, arms, bag
  const cv::Point2d head = project(s.cam, head_centre(p, s.cam));
  for (int attempt = 0; attempt < 12; ++attempt) {
    cv::Point2d target;
    if (attempt < 8 && rng.chance(0.5)) {  // centred on a body part
      const Ellipsoid& e = prims[static_cast<size_t>(rng.below(static_cast<int>(body_parts)))];
      target = project(s.cam, e.centre);
    } else {  // at 0.5-1 window from the head, any direction (also mostly outside the window)
      const double scale = s.cam.focal / (s.cam.height - c.window.scale_height_m);
      const double r = rng.uniform(0.5, 1.0) * c.window.window_m * scale;
      target = head + rotate({r, 0}, rng.uniform(0, 2 * M_PI));
    }
    s.target = target;
    const cv::Point2f f = calib0.image_to_floor(
        cv::Point2f(static_cast<float>(target.x), static_cast<float>(target.y)),
        c.window.head_height_m);
    s.floor_at = f;
    const ProvisionalWindow pw = provisional(s, calib0, c.window);
    const cv::Point2d hc = pw.to_canonical(head);
    if (std::hypot(hc.x - kCentre, hc.y - kCentre) >= kHeadExclusion) return;
  }
  s.show_body[0] = false;  // no luck (should not happen): the window shows the floor
}

}  // namespace

const char* negative_kind_name(NegativeKind k) {
  switch (k) {
    case NegativeKind::Floor:
      return "floor";
    case NegativeKind::Shadow:
      return "shadow";
    case NegativeKind::PartOfPerson:
      return "part_of_person";
    case NegativeKind::BetweenPeople:
      return "between_people";
    case NegativeKind::Object:
      return "object";
    case NegativeKind::Dark:
      return "dark";
  }
  return "unknown";
}

PatchSetConfig clamp_patch_config(PatchSetConfig c) {
  const PatchSetConfig d;
  const HeadWindowParams dw;
  c.positives = std::max(0, c.positives);
  c.negatives = std::max(0, c.negatives);
  c.min_tilt_deg = std::clamp(finite_or(c.min_tilt_deg, d.min_tilt_deg), 0.f, 75.f);
  c.max_tilt_deg =
      std::clamp(finite_or(c.max_tilt_deg, d.max_tilt_deg), c.min_tilt_deg + 0.5f, 80.f);
  c.jitter_px = std::clamp(finite_or(c.jitter_px, d.jitter_px), 0.f, 8.f);
  c.window.window_m = std::clamp(finite_or(c.window.window_m, dw.window_m), 0.2f, 2.f);
  c.window.scale_height_m =
      std::clamp(finite_or(c.window.scale_height_m, dw.scale_height_m), 0.5f, 2.2f);
  c.window.head_height_m =
      std::clamp(finite_or(c.window.head_height_m, dw.head_height_m), 0.5f, 2.2f);
  c.window.body_height_m =
      std::clamp(finite_or(c.window.body_height_m, dw.body_height_m), 0.5f, 2.5f);
  c.window.min_axis_px = std::clamp(finite_or(c.window.min_axis_px, dw.min_axis_px), 0.f, 100.f);
  return c;
}

PatchSample generate_positive(const PatchSetConfig& config, int index) {
  const PatchSetConfig c = clamp_patch_config(config);
  Rng rng(c.seed, kPositiveStream + static_cast<uint32_t>(index));
  Scene s = random_scene(rng, c);
  const cv::Point2d p = floor_point_at_tilt(rng, s.cam, c);
  const double heading = rng.uniform(0, 2 * M_PI);
  s.people.push_back(random_person(rng, p, heading));
  if (rng.chance(0.35)) {  // walking together: shoulder to shoulder or just behind
    const int others = rng.chance(0.3) ? 2 : 1;
    const cv::Point2d fwd(std::cos(heading), std::sin(heading)), left(-fwd.y, fwd.x);
    const double side = rng.chance(0.5) ? 1 : -1;
    for (int k = 0; k < others; ++k) {
      const double d = rng.uniform(0.4, 0.7);
      cv::Point2d off;
      if (k == 0) {
        off = rng.chance(0.7) ? left * (side * d) + fwd * rng.uniform(-0.1, 0.1)
                              : fwd * (rng.chance(0.5) ? d : -d) + left * rng.uniform(-0.15, 0.15);
      } else {
        off = left * (-side * d) + fwd * rng.uniform(-0.15, 0.15);
      }
      s.people.push_back(random_person(rng, p + off, heading + rng.uniform(-0.3, 0.3)));
    }
  }
  s.show_body.assign(s.people.size(), true);
  s.canonical_at = jitter(rng, c.jitter_px);
  s.floor_at = cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y));
  s.target = project(s.cam, head_centre(s.people[0], s.cam));
  PatchSample out;
  out.patch = render(rng, s, c.window);
  out.tilt_deg = static_cast<float>(view_tilt_deg(s.calib, s.floor_at, c.window));
  return out;
}

PatchSample generate_negative(const PatchSetConfig& config, int index) {
  const PatchSetConfig c = clamp_patch_config(config);
  Rng rng(c.seed, kNegativeStream + static_cast<uint32_t>(index));
  Scene s = random_scene(rng, c);
  const auto kind = static_cast<NegativeKind>(index % kNegativeKinds);
  s.canonical_at = jitter(rng, 2.0);
  const Calibration calib0 = calibration_of(s.cam);
  switch (kind) {
    case NegativeKind::Floor:
      floor_negative(rng, s, c);
      break;
    case NegativeKind::Shadow:
      shadow_negative(rng, s, c);
      hide_heads_in_window(s, calib0, c.window, 0);
      break;
    case NegativeKind::PartOfPerson:
      part_negative(rng, s, c, calib0);
      hide_heads_in_window(s, calib0, c.window, 1);
      break;
    case NegativeKind::BetweenPeople:
      between_negative(rng, s, c);
      break;
    case NegativeKind::Object:
      object_negative(rng, s, c);
      break;
    case NegativeKind::Dark:
      s.gain = rng.uniform(0.2, 0.45);
      s.noise = rng.uniform(2, 8);
      if (rng.chance(0.5))
        floor_negative(rng, s, c);
      else
        object_negative(rng, s, c);
      break;
  }
  PatchSample out;
  out.kind = kind;
  out.patch = render(rng, s, c.window);
  out.tilt_deg = static_cast<float>(view_tilt_deg(s.calib, s.floor_at, c.window));
  return out;
}

PatchSet generate_patches(const PatchSetConfig& config) {
  const PatchSetConfig c = clamp_patch_config(config);
  PatchSet set;
  set.positives.reserve(static_cast<size_t>(c.positives));
  set.positive_tilt_deg.reserve(static_cast<size_t>(c.positives));
  for (int i = 0; i < c.positives; ++i) {
    PatchSample s = generate_positive(c, i);
    set.positives.push_back(std::move(s.patch));
    set.positive_tilt_deg.push_back(s.tilt_deg);
  }
  set.negatives.reserve(static_cast<size_t>(c.negatives));
  set.negative_kinds.reserve(static_cast<size_t>(c.negatives));
  set.negative_tilt_deg.reserve(static_cast<size_t>(c.negatives));
  for (int i = 0; i < c.negatives; ++i) {
    PatchSample s = generate_negative(c, i);
    set.negatives.push_back(std::move(s.patch));
    set.negative_kinds.push_back(s.kind);
    set.negative_tilt_deg.push_back(s.tilt_deg);
  }
  return set;
}

cv::Mat patch_mosaic(const std::vector<cv::Mat>& patches, int cols) {
  if (patches.empty()) return {};
  cols = std::max(1, cols);
  int cw = 1, ch = 1;
  for (const cv::Mat& p : patches) cw = std::max(cw, p.cols), ch = std::max(ch, p.rows);
  const int n = static_cast<int>(patches.size());
  cols = std::min(cols, n);
  const int rows = (n + cols - 1) / cols;
  cv::Mat out = cv::Mat::zeros(rows * (ch + 1) - 1, cols * (cw + 1) - 1, CV_8UC1);
  for (int i = 0; i < n; ++i) {
    const cv::Mat& p = patches[static_cast<size_t>(i)];
    if (p.empty()) continue;
    cv::Mat grey;
    if (p.channels() == 3)
      cv::cvtColor(p, grey, cv::COLOR_BGR2GRAY);
    else
      grey = p;
    if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
    if (grey.channels() != 1) continue;
    const int r = i / cols, col = i % cols;
    grey.copyTo(out(cv::Rect(col * (cw + 1), r * (ch + 1), grey.cols, grey.rows)));
  }
  return out;
}

}  // namespace throng::vision
