#pragma once
// Internals of the synthetic camera (synthetic.hpp): random numbers, the camera model, the
// people and their bodies, and the renderer's primitives. Not a public interface.
//
// Rendering, per frame (everything in one thread, no allocation after the first frame except
// the frame's own image):
//   floor (static, rendered once per seed) -> soft shadows on the floor -> bodies ray-cast as
//   ellipsoids against a depth buffer (labels: which person each pixel shows) -> global
//   illumination gain (lights, drift, gradient) -> sensor noise from a precomputed tile at a
//   random offset -> true mask and per-person pixel counts from the labels.
// A ray's parameter t is the depth along the optical axis (Camera): along one ray, nearer the
// camera = smaller t.

#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/synthetic.hpp"

namespace throng::vision::synth {

// xoshiro256** (Blackman and Vigna), seeded through splitmix64; one generator per purpose
// (floor, noise tile, people, per-frame offsets) so that one option does not shift another's
// random stream.
class Rng {
public:
  Rng(uint64_t seed, uint64_t stream);
  uint64_t next();
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int below(int n) { return static_cast<int>(uniform() * n); }  // [0, n)
  bool chance(double p) { return uniform() < p; }
  double gauss();  // standard normal (Box-Muller)

private:
  uint64_t s_[4];
};

// Pinhole at height H above the nadir (cx, cy), tilted by `tilt` from looking straight down
// towards floor +y (0: straight down); image x along floor +x, image up towards floor +y.
// Principal point at the image centre, square pixels, no roll. In camera coordinates a point
// is (right, down, depth); a pixel's ray from the camera centre C is C + t D with
// D = right (u - u0) / f + down (v - v0) / f + axis, so t is the depth along the optical axis
// (straight down: H - z at the hit point).
struct Camera {
  double height = 4.5;
  double focal = 320;  // pixels
  double u0 = 319.5, v0 = 239.5;
  double cx = 0, cy = 0;
  int width = 640, image_height = 480;
  double sin_tilt = 0, cos_tilt = 1;
  // How far from the nadir the floor is modelled (and people walk) when the view reaches the
  // horizon or close to it, as a multiple of the height.
  static constexpr double kMaxRange = 4;

  [[nodiscard]] bool tilted() const { return sin_tilt != 0; }
  // Floor-frame unit vectors of the camera's axes.
  [[nodiscard]] cv::Vec3d down() const { return {0, -cos_tilt, -sin_tilt}; }
  [[nodiscard]] cv::Vec3d axis() const { return {0, sin_tilt, -cos_tilt}; }
  // Depth along the optical axis of a floor-frame point.
  [[nodiscard]] double depth(double /*x*/, double y, double z) const {
    return (y - cy) * sin_tilt - (z - height) * cos_tilt;
  }
  [[nodiscard]] cv::Point2d project(double x, double y, double z) const {
    const double dy = y - cy, dz = z - height;
    const double s = focal / std::max(1e-6, dy * sin_tilt - dz * cos_tilt);
    return {u0 + s * (x - cx), v0 + s * (-dy * cos_tilt - dz * sin_tilt)};
  }
  // The ray direction through pixel (u, v) in the floor frame (component 1 along the axis).
  [[nodiscard]] cv::Vec3d ray(double u, double v) const {
    const double a = (u - u0) / focal, b = (v - v0) / focal;
    return {a, -b * cos_tilt + sin_tilt, -b * sin_tilt - cos_tilt};
  }
  [[nodiscard]] cv::Matx33d floor_to_image() const {
    // Columns: K R's first two columns and K R (-C), R's rows the camera's axes.
    const cv::Matx33d k(focal, 0, u0, 0, focal, v0, 0, 0, 1);
    const cv::Vec3d r(1, 0, 0), d = down(), a = axis(), c(cx, cy, height);
    const cv::Matx33d rt(r[0], r[1], -r.dot(c), d[0], d[1], -d.dot(c), a[0], a[1], -a.dot(c));
    return k * rt;
  }
  [[nodiscard]] cv::Matx33d image_to_floor() const {
    if (!tilted()) {  // exact, as the untilted camera always had it
      const double k = height / focal;
      return {k, 0, cx - k * u0, 0, -k, cy + k * v0, 0, 0, 1};
    }
    return floor_to_image().inv();
  }
  // Floor rectangle whose points image inside the frame (x0, y0, x1, y1), within kMaxRange.
  [[nodiscard]] cv::Vec4d floor_view() const {
    if (!tilted()) {
      const double k = height / focal;
      return {cx - k * (u0 + 0.5), cy - k * (image_height - v0 - 0.5), cx + k * (width - u0 - 0.5),
              cy + k * (v0 + 0.5)};
    }
    // The image border sampled; rays above the horizon or too far are cut at kMaxRange.
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    const auto add = [&](double u, double v) {
      cv::Vec3d d = ray(u, v);
      const double reach = kMaxRange * height;
      cv::Point2d p;
      if (d[2] < -1e-9 && std::hypot(d[0], d[1]) * height / -d[2] <= reach) {
        p = {cx + d[0] * height / -d[2], cy + d[1] * height / -d[2]};
      } else {
        const double n = std::max(1e-9, std::hypot(d[0], d[1]));
        p = {cx + d[0] / n * reach, cy + d[1] / n * reach};
      }
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x),
      y1 = std::max(y1, p.y);
    };
    const double w = width - 0.5, h = image_height - 0.5;
    for (int i = 0; i <= 16; ++i) {
      const double f = i / 16.0;
      add(-0.5 + f * width, -0.5), add(-0.5 + f * width, h);
      add(-0.5, -0.5 + f * image_height), add(w, -0.5 + f * image_height);
    }
    return {x0, y0, x1, y1};
  }
};

struct Appearance {
  double height = 1.75;    // top of the head, metres
  double shoulder = 0.45;  // shoulder width
  double hip = 0.34;
  double depth = 0.24;  // chest, front to back
  double head_len = 0.2, head_wid = 0.155;
  cv::Vec3f hair, skin, shirt, shirt2, trousers, shoes, extra;  // BGR, 0..255
  bool bald = false;
  int hat = 0;  // 0 none, 1 beanie, 2 cap with a brim
  bool long_hair = false;
  bool short_sleeves = false;
  bool backpack = false;
  int pattern = 0;  // 0 plain, 1 horizontal stripes, 2 open jacket (shirt2 down the front)
  float stripes = 8;
};

struct Person {
  uint32_t id = 0;
  int group = 0;
  double lateral = 0;    // offset across the group's walking direction, metres
  cv::Point2d pos, vel;  // floor
  double heading = 0;    // body orientation, radians from +x
  double phase = 0;      // gait phase
  double speed = 0;      // current speed, for the gait
  Appearance look;
};

// A group (a person alone is a group of one) follows an anchor walking along a straight path
// from one edge of the scene to another, with a slow wobble, possibly stopping once.
struct Group {
  std::vector<int> members;  // indices into World::people
  bool active = false;
  double respawn_at = 0;  // seconds (when inactive)
  cv::Point2d start, dir, anchor;
  double length = 0;
  double speed = 1.3;
  double wobble = 0;  // heading offset, radians
  double speed_factor = 1;
  int stop_state = 0;    // 0 will not stop / done, 1 walking to the stop, 2 stopped
  double stop_at = 0;    // distance along the path
  double stop_left = 0;  // seconds
  double anchor_heading = 0;
};

// One ellipsoid: centre, three orthogonal unit axes and their semi-lengths (metres), colours and
// how it is textured. part selects the texture rule (see render.cpp).
enum class Part : uint8_t { Plain, Head, Torso, Hips, Brim };

struct Ellipsoid {
  cv::Vec3d centre;
  cv::Vec3d axis[3];  // axis[0] forward, axis[1] left, axis[2] up for body-aligned parts
  double semi[3];
  cv::Vec3f colour, colour2, colour3;
  Part part = Part::Plain;
  uint16_t label = 0;  // 1 + index of the person in World::people
  int pattern = 0;
  float stripes = 8;
  bool bald = false;
  int hat = 0;
};

struct Light {
  cv::Vec3d to_light;  // unit vector towards the light, floor frame (z up)
  cv::Point2d shadow;  // floor offset of a shadow per metre of height
  double ambient = 0.5, diffuse = 0.55;
};

// Rendering into caller-owned buffers.
struct Canvas {
  cv::Mat bgr;                     // CV_8UC3
  cv::Mat depth;                   // CV_32FC1, ray parameter t (H - z), +inf where nothing
  cv::Mat labels;                  // CV_16UC1, 0 floor, else 1 + person index
  std::vector<cv::Vec4i> hit_box;  // per person: x0, y0, x1, y1 of pixels its body covers
};

// The people: groups walking across the scene (the view plus a margin), entering and leaving,
// stopping, avoiding each other. Deterministic for a seed.
class World {
public:
  World(const SyntheticConfig& config, const Camera& cam);
  void step(double t, double dt);  // advance to time t (seconds) by dt
  [[nodiscard]] const std::vector<Person>& people() const { return people_; }
  // Whether people_[i] is in the scene now.
  [[nodiscard]] bool active(size_t i) const { return groups_[people_[i].group].active; }

private:
  void spawn(Group& g, bool inside);
  Appearance random_look();

  SyntheticConfig cfg_;
  cv::Vec4d view_, scene_;  // floor rectangles x0, y0, x1, y1
  Rng rng_;
  std::vector<Person> people_;
  std::vector<cv::Point2d> formation_;  // per person: forward, lateral offset from the anchor
  std::vector<Group> groups_;
  uint32_t next_id_ = 1;
};

SyntheticConfig clamp_synthetic_config(SyntheticConfig config);

// A random person's build and looks (the synthetic camera's people; also the training patches
// of the head detector, head_patches.cpp).
Appearance random_appearance(Rng& rng);

cv::Mat render_floor(const Camera& cam, uint64_t seed, bool zebra = false);
cv::Mat make_noise_tile(int width, int height, double sigma, uint64_t seed);
// A person's shadow on the floor, as alpha around the feet's pixel. A camera looking straight
// down images the floor at one scale everywhere, so there the shadow's image depends only on
// the person's build and the light and is made once per person (feet at the nadir); a tilted
// camera's sprite is made where the person stands, every frame.
struct ShadowSprite {
  cv::Mat alpha;                // CV_8UC1, 255 = full shadow
  cv::Point offset;             // of alpha's top-left from the feet's pixel
  std::vector<cv::Vec2i> rows;  // per row: first, last column with alpha > 0
};
ShadowSprite make_shadow_sprite(const Camera& cam, const Light& light, const Appearance& look,
                                double softness, cv::Point2d feet);
inline ShadowSprite make_shadow_sprite(const Camera& cam, const Light& light,
                                       const Appearance& look) {
  return make_shadow_sprite(cam, light, look, 1.0, {cam.cx, cam.cy});
}
void draw_shadow(const Camera& cam, const ShadowSprite& sprite, cv::Point2d feet, double strength,
                 const cv::Mat& floor, cv::Mat& bgr);
void body_ellipsoids(const Person& p, const Camera& cam, uint16_t label,
                     std::vector<Ellipsoid>& out);
void draw_ellipsoid(const Camera& cam, const Light& light, const Ellipsoid& e, Canvas& canvas);
// Conservative image box (x0, y0, x1, y1) of an ellipsoid, unclipped.
cv::Vec4d ellipsoid_image_box(const Camera& cam, const Ellipsoid& e);
// bgr = saturate(bgr * gain(x, y) + noise); gain = base * (1 + gradient * ((x/W - 1/2) gx +
// (y/H - 1/2) gy)).
void apply_gain_and_noise(cv::Mat& bgr, double base, double gradient, cv::Point2d gradient_dir,
                          const cv::Mat& noise_tile, int offset_x, int offset_y);

}  // namespace throng::vision::synth
