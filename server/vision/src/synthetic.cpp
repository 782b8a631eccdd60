// The synthetic camera (synthetic.hpp): frames, ground truth, true masks and the true camera.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <ostream>
#include <thread>

#include "synthetic_internal.hpp"

namespace throng::vision {

using synth::Camera;
using synth::Canvas;
using synth::Ellipsoid;
using synth::Light;
using synth::Rng;
using synth::World;

struct SyntheticSource::Impl {
  explicit Impl(const SyntheticConfig& c);
  void render(cv::Mat& image);
  [[nodiscard]] int64_t frame_at(double t) const {
    return std::max<int64_t>(0, static_cast<int64_t>(std::ceil(t * cfg.fps - 1e-6)));
  }

  SyntheticConfig cfg;
  SourceInfo info;
  Camera cam;
  Light light;
  Calibration calib;
  World world;
  cv::Mat floor, noise_tile;
  Canvas canvas;
  cv::Mat mask;
  std::vector<GroundTruthPerson> gt;
  std::vector<Ellipsoid> prims;
  std::vector<size_t> order;
  std::vector<int> counts;
  std::vector<cv::Vec4d> full_box;
  std::vector<size_t> head_prim;             // per person: index into prims of its head
  std::vector<synth::ShadowSprite> shadows;  // per person slot, made when its id changes
  std::vector<uint32_t> shadow_ids;
  Rng frame_rng;
  cv::Point2d gradient_dir;
  int64_t index = 0;
  std::chrono::steady_clock::time_point start;
};

namespace {

Camera make_camera(const SyntheticConfig& c) {
  Camera cam;
  cam.height = c.camera_height_m;
  cam.width = c.width;
  cam.image_height = c.height;
  cam.u0 = (c.width - 1) * 0.5;
  cam.v0 = (c.height - 1) * 0.5;
  cam.focal = c.width * 0.5 / std::tan(c.fov_deg * M_PI / 360.0);
  cam.cx = c.cx;
  cam.cy = c.cy;
  if (c.tilt_deg > 0) {
    cam.sin_tilt = std::sin(c.tilt_deg * M_PI / 180);
    cam.cos_tilt = std::cos(c.tilt_deg * M_PI / 180);
  }
  return cam;
}

// The area of an ellipsoid's image, as the diameter of a circle of that area (pixels): the
// outline of a quadric under a pinhole is a conic, its dual the camera's projection of the dual
// quadric (Hartley and Zisserman, Multiple View Geometry, 2nd ed., eq. 8.5). 0 where the
// ellipsoid reaches behind the camera's plane (no closed outline).
double ellipsoid_image_diameter(const Camera& cam, const Ellipsoid& e) {
  // P = K [R | -R C], R's rows the camera's axes in the floor frame.
  const cv::Vec3d rows[3] = {{1, 0, 0}, cam.down(), cam.axis()};
  const cv::Vec3d c(cam.cx, cam.cy, cam.height);
  cv::Matx34d rt;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) rt(i, k) = rows[i][k];
    rt(i, 3) = -rows[i].dot(c);
  }
  const cv::Matx33d k(cam.focal, 0, cam.u0, 0, cam.focal, cam.v0, 0, 0, 1);
  // Q* = H diag(1, 1, 1, -1) H^T with H the unit sphere's map onto the ellipsoid.
  cv::Matx44d h = cv::Matx44d::zeros();
  for (int i = 0; i < 3; ++i) {
    for (int r = 0; r < 3; ++r) h(r, i) = e.axis[i][r] * e.semi[i];
    h(i, 3) = e.centre[i];
  }
  h(3, 3) = 1;
  const cv::Matx44d q = h * cv::Matx44d(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1) * h.t();
  const cv::Matx34d p = k * rt;
  cv::Matx33d dual = p * q * p.t();
  if (!(dual(2, 2) < 0)) return 0;
  dual *= -1 / dual(2, 2);
  // Normalised, the dual of the ellipse (x - x0)^T S^-1 (x - x0) = 1 is
  // [[S - x0 x0^T, -x0], [-x0^T, -1]]; its area is pi sqrt(det S).
  const double x0 = -dual(0, 2), y0 = -dual(1, 2);
  const double sxx = dual(0, 0) + x0 * x0, syy = dual(1, 1) + y0 * y0, sxy = dual(0, 1) + x0 * y0;
  const double det = sxx * syy - sxy * sxy;
  return det > 0 ? 2 * std::pow(det, 0.25) : 0;
}

Light make_light(const SyntheticConfig& c) {
  const double az = c.light_azimuth_deg * M_PI / 180, el = c.light_elevation_deg * M_PI / 180;
  Light l;
  l.to_light = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  const double cot = std::cos(el) / std::sin(el);
  l.shadow = {-std::cos(az) * cot, -std::sin(az) * cot};
  return l;
}

}  // namespace

SyntheticSource::Impl::Impl(const SyntheticConfig& c)
    : cfg(synth::clamp_synthetic_config(c)),
      cam(make_camera(cfg)),
      light(make_light(cfg)),
      world(cfg, cam),
      frame_rng(cfg.seed, 4) {
  info.uri = "synthetic:" + format_synthetic_options(cfg);
  info.width = cfg.width;
  info.height = cfg.height;
  info.fps = cfg.fps;
  info.live = cfg.realtime;
  auto cal = Calibration::from_homography(
      cam.image_to_floor(), cv::Size(cfg.width, cfg.height), std::nullopt,
      CameraGeometry{cfg.camera_height_m, cv::Point2d(cfg.cx, cfg.cy)});
  if (cal) calib = std::move(*cal);
  floor = synth::render_floor(cam, cfg.seed, cfg.floor == SyntheticFloor::Zebra);
  noise_tile = synth::make_noise_tile(cfg.width, cfg.height, cfg.noise, cfg.seed);
  canvas.depth.create(cfg.height, cfg.width, CV_32FC1);
  canvas.labels.create(cfg.height, cfg.width, CV_16UC1);
  mask = cv::Mat::zeros(cfg.height, cfg.width, CV_8UC1);
  Rng grad(cfg.seed, 5);
  const double ang = grad.uniform(0, 2 * M_PI);
  gradient_dir = {std::cos(ang), std::sin(ang)};
}

void SyntheticSource::Impl::render(cv::Mat& image) {
  floor.copyTo(image);
  canvas.bgr = image;
  canvas.depth.setTo(std::numeric_limits<float>::infinity());
  canvas.labels.setTo(0);
  const auto& people = world.people();
  const size_t n = people.size();
  canvas.hit_box.assign(
      n, cv::Vec4i(std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), -1, -1));
  full_box.assign(n, cv::Vec4d(1e300, 1e300, -1e300, -1e300));

  shadows.resize(n);
  shadow_ids.resize(n, 0);
  for (size_t i = 0; i < n && cfg.shadow > 0; ++i) {
    if (!world.active(i)) continue;
    if (cam.tilted()) {
      shadows[i] =
          synth::make_shadow_sprite(cam, light, people[i].look, cfg.shadow_softness, people[i].pos);
    } else if (shadow_ids[i] != people[i].id) {
      shadows[i] = synth::make_shadow_sprite(cam, light, people[i].look, cfg.shadow_softness,
                                             {cam.cx, cam.cy});
      shadow_ids[i] = people[i].id;
    }
    synth::draw_shadow(cam, shadows[i], people[i].pos, cfg.shadow, floor, image);
  }

  prims.clear();
  head_prim.assign(n, std::numeric_limits<size_t>::max());
  for (size_t i = 0; i < n; ++i) {
    if (!world.active(i)) continue;
    const size_t first = prims.size();
    synth::body_ellipsoids(people[i], cam, static_cast<uint16_t>(i + 1), prims);
    for (size_t k = first; k < prims.size(); ++k)
      if (prims[k].part == synth::Part::Head) head_prim[i] = k;
  }
  // Farthest first (looking straight down: lowest first): the depth test decides what shows;
  // the order only matters for anti-aliased edges, which blend over what is already drawn.
  order.resize(prims.size());
  std::iota(order.begin(), order.end(), size_t{0});
  if (cam.tilted()) {
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      const cv::Vec3d& ca = prims[a].centre;
      const cv::Vec3d& cb = prims[b].centre;
      return cam.depth(ca[0], ca[1], ca[2]) > cam.depth(cb[0], cb[1], cb[2]);
    });
  } else {
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return prims[a].centre[2] < prims[b].centre[2]; });
  }
  for (size_t k : order) {
    const Ellipsoid& e = prims[k];
    synth::draw_ellipsoid(cam, light, e, canvas);
    const cv::Vec4d b = synth::ellipsoid_image_box(cam, e);
    cv::Vec4d& fb = full_box[e.label - 1];
    fb[0] = std::min(fb[0], b[0]), fb[1] = std::min(fb[1], b[1]);
    fb[2] = std::max(fb[2], b[2]), fb[3] = std::max(fb[3], b[3]);
  }

  // Illumination.
  const double t = static_cast<double>(index) / cfg.fps;
  bool on = true;
  for (const LightEvent& ev : cfg.lights)
    if (frame_at(ev.time_s) <= index) on = ev.on;
  double gain = on ? 1.0 : cfg.off_gain;
  if (cfg.drift > 0) gain *= 1 + cfg.drift * std::sin(2 * M_PI * t / cfg.drift_period_s);
  const int ox = noise_tile.empty() ? 0 : frame_rng.below(192);
  const int oy = noise_tile.empty() ? 0 : frame_rng.below(64);
  synth::apply_gain_and_noise(image, gain, on ? 0.0 : cfg.off_gradient, gradient_dir, noise_tile,
                              ox, oy);

  // True mask and who is visible.
  counts.assign(n, 0);
  for (int v = 0; v < cfg.height; ++v) {
    const auto* lp = canvas.labels.ptr<uint16_t>(v);
    auto* mp = mask.ptr<uint8_t>(v);
    for (int u = 0; u < cfg.width; ++u) {
      const uint16_t l = lp[u];
      mp[u] = l ? 255 : 0;
      if (l) ++counts[l - 1];
    }
  }
  gt.clear();
  for (size_t i = 0; i < n; ++i) {
    if (!world.active(i)) continue;
    const synth::Person& p = people[i];
    GroundTruthPerson g;
    g.id = p.id;
    g.floor = cv::Point2f(static_cast<float>(p.pos.x), static_cast<float>(p.pos.y));
    const cv::Point2d head = cam.project(p.pos.x, p.pos.y, p.look.height);
    g.head_image = cv::Point2f(static_cast<float>(head.x), static_cast<float>(head.y));
    g.height_m = static_cast<float>(p.look.height);
    if (head_prim[i] < prims.size()) {
      // The ellipsoid as drawn, so the point follows whatever the body model does with it.
      const Ellipsoid& e = prims[head_prim[i]];
      const cv::Point2d hc = cam.project(e.centre[0], e.centre[1], e.centre[2]);
      g.head_centre = cv::Point2f(static_cast<float>(hc.x), static_cast<float>(hc.y));
      g.head_diameter_px = static_cast<float>(ellipsoid_image_diameter(cam, e));
    }
    const cv::Vec4i& hb = canvas.hit_box[i];
    if (hb[2] >= hb[0]) {
      g.box =
          cv::Rect2f(static_cast<float>(hb[0]) - 0.5f, static_cast<float>(hb[1]) - 0.5f,
                     static_cast<float>(hb[2] - hb[0] + 1), static_cast<float>(hb[3] - hb[1] + 1));
    }
    g.visible = counts[i] > 0;
    const cv::Vec4d& fb = full_box[i];
    const double area = (fb[2] - fb[0]) * (fb[3] - fb[1]);
    const double cw = std::min(fb[2], cfg.width - 0.5) - std::max(fb[0], -0.5);
    const double ch = std::min(fb[3], cfg.height - 0.5) - std::max(fb[1], -0.5);
    g.visibility = area > 0 && cw > 0 && ch > 0 ? static_cast<float>(cw * ch / area) : 0.f;
    gt.push_back(g);
  }
  std::sort(gt.begin(), gt.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
}

SyntheticSource::SyntheticSource(SyntheticConfig config) : impl_(std::make_unique<Impl>(config)) {}

SyntheticSource::~SyntheticSource() = default;

const SourceInfo& SyntheticSource::info() const {
  return impl_->info;
}

Result<Frame> SyntheticSource::next() {
  Impl& s = *impl_;
  if (s.cfg.frames >= 0 && s.index >= s.cfg.frames)
    return Error{ErrorCode::EndOfStream,
                 s.info.uri + ": end of stream after " + std::to_string(s.cfg.frames) + " frames"};
  const double t = static_cast<double>(s.index) / s.cfg.fps;
  if (s.index > 0) s.world.step(t, 1.0 / s.cfg.fps);
  if (s.cfg.realtime) {
    const auto now = std::chrono::steady_clock::now();
    if (s.index == 0) s.start = now;
    std::this_thread::sleep_until(s.start +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(t)));
  }
  Frame f;
  f.index = s.index;
  f.timestamp_s = t;
  s.render(f.image);
  ++s.index;
  return f;
}

const std::vector<GroundTruthPerson>& SyntheticSource::ground_truth() const {
  return impl_->gt;
}
const cv::Mat& SyntheticSource::true_mask() const {
  return impl_->mask;
}
const Calibration& SyntheticSource::calibration() const {
  return impl_->calib;
}
const SyntheticConfig& SyntheticSource::config() const {
  return impl_->cfg;
}

std::vector<int64_t> SyntheticSource::illumination_event_frames() const {
  std::vector<int64_t> frames;
  bool on = true;
  int64_t last = -1;
  for (const LightEvent& ev : impl_->cfg.lights) {
    const int64_t f = impl_->frame_at(ev.time_s);
    if (ev.on == on) continue;
    on = ev.on;
    if (impl_->cfg.frames >= 0 && f >= impl_->cfg.frames) continue;
    if (f == last) {
      frames.pop_back();  // off and on at the same frame: nothing happens there
      last = -1;
      continue;
    }
    frames.push_back(f);
    last = f;
  }
  return frames;
}

void write_mot_line(std::ostream& out, int64_t frame_index, const GroundTruthPerson& p) {
  char buf[192];
  const int n = std::snprintf(buf, sizeof buf, "%lld,%u,%.2f,%.2f,%.2f,%.2f,%d,%.4f,%.4f,0\n",
                              static_cast<long long>(frame_index + 1), p.id, p.box.x, p.box.y,
                              p.box.width, p.box.height, p.visible ? 1 : 0, p.floor.x, p.floor.y);
  if (n > 0) out.write(buf, std::min<std::streamsize>(n, sizeof buf - 1));
}

}  // namespace throng::vision
