// The synthetic camera's renderer: shadows, bodies as ray-cast ellipsoids, the
// illumination gain and the sensor noise (synthetic_floor.cpp the floor; synthetic_internal.hpp
// has the frame's pipeline).

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "synthetic_internal.hpp"
#include "synthetic_texture.hpp"

namespace throng::vision::synth {
namespace {

uint64_t rotl(uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

uint8_t to_u8f(float v) {
  return static_cast<uint8_t>(v <= 0 ? 0 : (v >= 255 ? 255 : static_cast<int>(v + 0.5f)));
}

// 1 / sqrt(x) to 0.2 % (one Newton step on the classic bit-level guess): shading only.
float fast_inv_sqrt(float x) {
  const float y = std::bit_cast<float>(0x5f375a86u - (std::bit_cast<uint32_t>(x) >> 1));
  return y * (1.5f - 0.5f * x * y * y);
}

// The pixel nearest to an image coordinate; one far outside the image (a point a tilted camera
// sees at a grazing depth) stays far outside, without overflowing an int.
int nearest_pixel(double v) {
  return static_cast<int>(std::floor(std::clamp(v, -1e6, 1e6) + 0.5));
}

}  // namespace

Rng::Rng(uint64_t seed, uint64_t stream) {
  uint64_t x = seed ^ (stream * 0xd1b54a32d192ed03ULL + 0x8bb84b93962eacc9ULL);
  for (uint64_t& s : s_) s = splitmix64(x);
}

uint64_t Rng::next() {
  const uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::gauss() {
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

cv::Mat make_noise_tile(int width, int height, double sigma, uint64_t seed) {
  if (sigma <= 0) return {};
  Rng rng(seed, 2);
  cv::Mat tile(std::min(height, 512) + 64, width * 3 + 192, CV_8SC1);
  for (int r = 0; r < tile.rows; ++r) {
    auto* p = tile.ptr<int8_t>(r);
    for (int c = 0; c < tile.cols; ++c) {
      const long v = std::lround(sigma * rng.gauss());
      p[c] = static_cast<int8_t>(std::clamp(v, -127L, 127L));
    }
  }
  return tile;
}

// ---------------------------------------------------------------------------------------------
// A person's shadow on the floor: the body (feet to shoulders) as a tapered capsule and the
// head as a short one, cast along the light, with a penumbra that widens with the height of
// what casts it, and a contact shadow at the feet. The floor is darkened towards
// (1 - strength); where shadows overlap the darker one wins (one light).
ShadowSprite make_shadow_sprite(const Camera& cam, const Light& light, const Appearance& look,
                                double softness, cv::Point2d feet) {
  const double h = look.height;
  const cv::Point2d P = feet, sd = light.shadow;
  // Pixels per metre on the floor at the feet (one scale everywhere for a camera looking
  // down; a tilted one's shrinks with the depth, and foreshortening is left out).
  const double ppm = cam.focal / std::max(0.1, cam.depth(P.x, P.y, 0));
  // Penumbra half-widths: a contact blur plus a part growing with the height of what casts
  // it (an extended light source); softness 0 is a point light, a hard edge of about a pixel.
  const double blur0 = std::max(0.04 * softness, 0.6 / ppm), blur_h = 0.06 * softness;
  // Segments in pixels: a, b, radius and half penumbra at a and at b.
  struct Seg {
    float ax, ay, bx, by, ra, rb, wa, wb;
    float dx, dy, inv_len2, len;  // b - a, 1 / |b - a|^2, |b - a|
  };
  const auto seg = [&](cv::Point2d a, cv::Point2d b, double ra, double rb, double wa, double wb) {
    // A tilted camera may look away from part of a long shadow: the part behind the image
    // plane is cut off (the image of a point there is meaningless).
    constexpr double kMinDepth = 0.3;
    const double depth_a = cam.depth(a.x, a.y, 0), depth_b = cam.depth(b.x, b.y, 0);
    if (depth_a < kMinDepth) a = b;
    if (depth_b < kMinDepth && depth_a >= kMinDepth)
      b = a + (b - a) * ((depth_a - kMinDepth) / (depth_a - depth_b));
    if (cam.depth(a.x, a.y, 0) < kMinDepth) b = a = feet;
    const cv::Point2d ia = cam.project(a.x, a.y, 0), ib = cam.project(b.x, b.y, 0);
    Seg s{};
    s.ax = static_cast<float>(ia.x), s.ay = static_cast<float>(ia.y);
    s.bx = static_cast<float>(ib.x), s.by = static_cast<float>(ib.y);
    s.ra = static_cast<float>(ra * ppm), s.rb = static_cast<float>(rb * ppm);
    s.wa = static_cast<float>(wa * ppm), s.wb = static_cast<float>(wb * ppm);
    s.dx = s.bx - s.ax, s.dy = s.by - s.ay;
    const float l2 = s.dx * s.dx + s.dy * s.dy;
    s.inv_len2 = l2 > 1e-6f ? 1 / l2 : 0;
    s.len = std::sqrt(l2);
    return s;
  };
  const double head_r = look.head_wid * 0.5 + 0.01;
  const Seg segs[2] = {
      seg(P, P + sd * (0.8 * h), 0.12, look.shoulder * 0.47, blur0, blur0 + blur_h * 0.8 * h),
      seg(P + sd * (h - 0.25), P + sd * (h - 0.04), head_r, head_r * 0.8,
          blur0 + blur_h * (h - 0.25), blur0 + blur_h * h),
  };
  const cv::Point2d pc = cam.project(P.x, P.y, 0);
  const auto pcx = static_cast<float>(pc.x), pcy = static_cast<float>(pc.y);
  const auto contact_r = static_cast<float>(0.4 * ppm);  // contact shadow at the feet
  const float inv_c2 = 4 / (contact_r * contact_r);

  // The x-interval of row y within distance R of a segment (a convex set meets a line in an
  // interval): the discs at both ends and the band between them.
  const auto row_span = [](const Seg& s, float R, float y, float& lo, float& hi) {
    const auto disc = [&](float cx, float cy) {
      const float dy = y - cy;
      if (dy * dy > R * R) return;
      const float w = std::sqrt(R * R - dy * dy);
      lo = std::min(lo, cx - w), hi = std::max(hi, cx + w);
    };
    disc(s.ax, s.ay);
    disc(s.bx, s.by);
    if (s.len > 1e-3f) {
      const float ux = s.dx / s.len, uy = s.dy / s.len;  // along; normal (-uy, ux)
      // Band: |-uy (x - ax) + ux (y - ay)| <= R and 0 <= ux (x - ax) + uy (y - ay) <= len.
      float blo = -1e30f, bhi = 1e30f;
      const auto clip = [&](float coef, float off, float mn,
                            float mx) {  // mn <= coef x + off <= mx
        if (std::abs(coef) < 1e-6f) {
          if (off < mn || off > mx) blo = 1e30f, bhi = -1e30f;
          return;
        }
        float a = (mn - off) / coef, b = (mx - off) / coef;
        if (a > b) std::swap(a, b);
        blo = std::max(blo, a), bhi = std::min(bhi, b);
      };
      clip(-uy, uy * s.ax + ux * (y - s.ay), -R, R);
      clip(ux, -ux * s.ax + uy * (y - s.ay), 0, s.len);
      if (blo <= bhi) lo = std::min(lo, blo), hi = std::max(hi, bhi);
    }
  };
  float ylo = pcy - contact_r, yhi = pcy + contact_r;
  float xlo = pcx - contact_r, xhi = pcx + contact_r;
  for (const Seg& s : segs) {
    const float R = std::max(s.ra + s.wa, s.rb + s.wb);
    ylo = std::min({ylo, s.ay - R, s.by - R}), yhi = std::max({yhi, s.ay + R, s.by + R});
    xlo = std::min({xlo, s.ax - R, s.bx - R}), xhi = std::max({xhi, s.ax + R, s.bx + R});
  }
  if (cam.tilted()) {  // made where the person stands: only what can show in the image
    xlo = std::max(xlo, -2.f), ylo = std::max(ylo, -2.f);
    xhi = std::min(xhi, static_cast<float>(cam.width + 2));
    yhi = std::min(yhi, static_cast<float>(cam.image_height + 2));
    if (xhi < xlo || yhi < ylo) return {};
  }
  // The sprite: alpha on whole pixels around the feet's pixel (u0, v0 rounded).
  const int fu = nearest_pixel(pcx), fv = nearest_pixel(pcy);
  const int sx0 = static_cast<int>(std::floor(xlo)), sy0 = static_cast<int>(std::floor(ylo));
  const int sx1 = static_cast<int>(std::ceil(xhi)), sy1 = static_cast<int>(std::ceil(yhi));
  ShadowSprite sprite;
  sprite.offset = {sx0 - fu, sy0 - fv};
  sprite.alpha = cv::Mat::zeros(sy1 - sy0 + 1, sx1 - sx0 + 1, CV_8UC1);
  sprite.rows.assign(static_cast<size_t>(sprite.alpha.rows), cv::Vec2i(1, 0));
  for (int v = sy0; v <= sy1; ++v) {
    const auto y = static_cast<float>(v);
    float lo = 1e30f, hi = -1e30f;
    for (const Seg& s : segs) row_span(s, std::max(s.ra + s.wa, s.rb + s.wb), y, lo, hi);
    {
      const float dy = y - pcy;
      if (dy * dy < contact_r * contact_r) {
        const float w = std::sqrt(contact_r * contact_r - dy * dy);
        lo = std::min(lo, pcx - w), hi = std::max(hi, pcx + w);
      }
    }
    const int u0 = std::max(sx0, static_cast<int>(std::floor(lo)));
    const int u1 = std::min(sx1, static_cast<int>(std::ceil(hi)));
    auto* out = sprite.alpha.ptr<uint8_t>(v - sy0);
    int first = sx1 - sx0 + 1, last = -1;  // columns of the sprite
    for (int u = u0; u <= u1; ++u) {
      const auto x = static_cast<float>(u);
      float alpha = 0;
      for (const Seg& s : segs) {
        const float qx = x - s.ax, qy = y - s.ay;
        const float t = std::clamp((qx * s.dx + qy * s.dy) * s.inv_len2, 0.f, 1.f);
        const float cx = qx - s.dx * t, cy = qy - s.dy * t;
        const float d2 = cx * cx + cy * cy;
        const float r = s.ra + (s.rb - s.ra) * t, w = s.wa + (s.wb - s.wa) * t;
        if (d2 >= (r + w) * (r + w)) continue;
        const float e = std::clamp((std::sqrt(d2) - (r - w)) / (2 * w), 0.f, 1.f);
        alpha = std::max(alpha, 1 - e * e * (3 - 2 * e));
      }
      const float dcx = x - pcx, dcy = y - pcy;
      const float c = 1 - (dcx * dcx + dcy * dcy) * inv_c2 * 0.25f;
      if (c > 0) alpha = std::max(alpha, 0.8f * c * c * c);
      const auto a8 = static_cast<int>(alpha * 255 + 0.5f);
      if (a8 < 1) continue;
      out[u - sx0] = static_cast<uint8_t>(std::min(a8, 255));
      first = std::min(first, u - sx0), last = std::max(last, u - sx0);
    }
    sprite.rows[static_cast<size_t>(v - sy0)] = cv::Vec2i(first, last);
  }
  return sprite;
}

// The floor under the sprite darkened towards (1 - strength); where shadows overlap the darker
// wins (one light).
void draw_shadow(const Camera& cam, const ShadowSprite& sprite, cv::Point2d feet, double strength,
                 const cv::Mat& floor, cv::Mat& bgr) {
  if (strength <= 0 || sprite.alpha.empty()) return;
  const cv::Point2d fp = cam.project(feet.x, feet.y, 0);
  const int ox = nearest_pixel(fp.x) + sprite.offset.x;
  const int oy = nearest_pixel(fp.y) + sprite.offset.y;
  const int sq = static_cast<int>(strength * 256 + 0.5);
  for (int r = 0; r < sprite.alpha.rows; ++r) {
    const int v = oy + r;
    if (v < 0 || v >= bgr.rows) continue;
    const cv::Vec2i span = sprite.rows[static_cast<size_t>(r)];
    const int c0 = std::max(span[0], -ox), c1 = std::min(span[1], bgr.cols - 1 - ox);
    const auto* a = sprite.alpha.ptr<uint8_t>(r);
    auto* out = bgr.ptr<uint8_t>(v) + 3 * ox;
    const auto* fl = floor.ptr<uint8_t>(v) + 3 * ox;
    for (int c = c0; c <= c1; ++c) {
      const int g = 256 - ((sq * a[c] + 128) >> 8);
      for (int ch = 0; ch < 3; ++ch) {
        const auto shaded = static_cast<uint8_t>((fl[3 * c + ch] * g + 128) >> 8);
        out[3 * c + ch] = std::min(out[3 * c + ch], shaded);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Bodies. s scales lengths with the person's height; the gait swings the legs and arms
// (opposite phases) with an amplitude that grows with the walking speed, so a person standing
// still has feet together and arms down.
void body_ellipsoids(const Person& p, const Camera& cam, uint16_t label,
                     std::vector<Ellipsoid>& out) {
  const Appearance& a = p.look;
  const double h = a.height, s = h / 1.75;
  const cv::Vec3d up(0, 0, 1);
  const double walk = std::min(1.0, p.speed / 1.3);
  const double sp = std::sin(p.phase);
  const auto dir_of = [](double ang) { return cv::Vec3d(std::cos(ang), std::sin(ang), 0); };
  const cv::Vec3d d = dir_of(p.heading), n(-d[1], d[0], 0);
  const cv::Vec3d ds = dir_of(p.heading + 0.09 * walk * sp), ns(-ds[1], ds[0], 0);
  const cv::Vec3d dh = dir_of(p.heading - 0.05 * walk * sp), nh(-dh[1], dh[0], 0);
  const cv::Vec3d P(p.pos.x, p.pos.y, 0);
  const auto at = [&](const cv::Vec3d& base, double z) { return cv::Vec3d(base[0], base[1], z); };

  const auto body = [&](const cv::Vec3d& c, const cv::Vec3d& fwd, const cv::Vec3d& left, double sa,
                        double sb, double sc, const cv::Vec3f& colour,
                        Part part = Part::Plain) -> Ellipsoid& {
    Ellipsoid e;
    e.centre = c;
    e.axis[0] = fwd;
    e.axis[1] = left;
    e.axis[2] = up;
    e.semi[0] = sa;
    e.semi[1] = sb;
    e.semi[2] = sc;
    e.colour = e.colour2 = e.colour3 = colour;
    e.part = part;
    e.label = label;
    out.push_back(e);
    return out.back();
  };
  const auto limb = [&](const cv::Vec3d& p0, const cv::Vec3d& p1, double r,
                        const cv::Vec3f& colour) {
    cv::Vec3d ax = p1 - p0;
    const double len = cv::norm(ax);
    ax = len > 1e-9 ? ax / len : up;
    cv::Vec3d side = ax.cross(up);
    const double sl = cv::norm(side);
    side = sl > 1e-6 ? side / sl : n;
    Ellipsoid e;
    e.centre = (p0 + p1) * 0.5;
    e.axis[0] = ax;
    e.axis[1] = side;
    e.axis[2] = ax.cross(side);
    e.semi[0] = len * 0.5 + r * 0.6;
    e.semi[1] = e.semi[2] = r;
    e.colour = e.colour2 = e.colour3 = colour;
    e.label = label;
    out.push_back(e);
  };
  (void)cam;

  // Legs and feet.
  const double stride = 0.32 * s * walk;
  for (int side = -1; side <= 1; side += 2) {
    const double f = side * stride * sp;
    const cv::Vec3d hip = at(P + nh * (side * 0.085 * s), 0.50 * h);
    const cv::Vec3d knee = at(P + n * (side * 0.09 * s) + d * (0.5 * f + 0.04 * s), 0.27 * h);
    const cv::Vec3d ankle = at(P + n * (side * 0.09 * s) + d * f, 0.07);
    limb(hip, knee, 0.075 * s, a.trousers);
    limb(knee, ankle, 0.055 * s, a.trousers);
    body(at(P + n * (side * 0.09 * s) + d * (f + 0.06 * s), 0.045), d, n, 0.13 * s, 0.05 * s, 0.045,
         a.shoes);
  }
  // Hips (trousers, the shirt's hem on top) and chest/shoulders.
  Ellipsoid& hips =
      body(at(P, 0.55 * h), dh, nh, a.depth * 0.45, a.hip * 0.5, 0.095 * h, a.trousers, Part::Hips);
  hips.colour2 = a.shirt;
  Ellipsoid& chest = body(at(P - ds * 0.01, 0.715 * h), ds, ns, a.depth * 0.5, a.shoulder * 0.5,
                          0.115 * h, a.shirt, Part::Torso);
  chest.colour2 = a.shirt2;
  chest.pattern = a.pattern;
  chest.stripes = a.stripes;
  // Arms: upper arm, forearm, hand.
  const double swing = 0.17 * s * walk;
  const cv::Vec3f forearm = a.short_sleeves ? a.skin : a.shirt;
  for (int side = -1; side <= 1; side += 2) {
    const double f = -side * swing * sp;
    const double off = a.shoulder * 0.5 - 0.05 * s;
    const cv::Vec3d shoulder = at(P + ns * (side * off), 0.80 * h);
    const cv::Vec3d elbow = at(P + ns * (side * (off + 0.01)) + d * (0.45 * f), 0.615 * h);
    const cv::Vec3d wrist = at(P + n * (side * (off + 0.015)) + d * f, 0.475 * h);
    limb(shoulder, elbow, 0.05 * s, a.shirt);
    limb(elbow, wrist, 0.042 * s, forearm);
    body(at(P + n * (side * (off + 0.015)) + d * (f * 1.1), 0.44 * h), d, n, 0.045 * s, 0.028 * s,
         0.055 * s, a.skin);
  }
  if (a.backpack)
    body(at(P - ds * (a.depth * 0.5 + 0.06), 0.68 * h), ds, ns, 0.08, 0.15 * s, 0.19 * s, a.extra);
  // Neck, hair, head.
  const double head_c = 0.115 * std::sqrt(s);
  body(at(P, h - 2 * head_c - 0.03), d, n, 0.05 * s, 0.055 * s, 0.07, a.skin);
  if (a.long_hair && a.hat == 0)
    body(at(P - d * 0.07, h - 0.21), d, n, 0.07 * s, 0.085 * s, 0.13, a.hair);
  if (a.hat == 2) {
    Ellipsoid& brim =
        body(at(P + d * 0.1, h - head_c * 0.75), d, n, 0.075 * s, 0.085 * s, 0.012, a.extra);
    brim.part = Part::Brim;
  }
  Ellipsoid& head =
      body(at(P, h - head_c), d, n, a.head_len * 0.5, a.head_wid * 0.5, head_c, a.hair, Part::Head);
  head.colour2 = a.skin;
  head.colour3 = a.extra;
  head.bald = a.bald;
  head.hat = a.hat;
}

cv::Vec4d ellipsoid_image_box(const Camera& cam, const Ellipsoid& e) {
  double ext[3];
  for (int k = 0; k < 3; ++k) {
    double s2 = 0;
    for (int i = 0; i < 3; ++i) s2 += (e.axis[i][k] * e.semi[i]) * (e.axis[i][k] * e.semi[i]);
    ext[k] = std::sqrt(s2);
  }
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int c = 0; c < 8; ++c) {
    const double x = e.centre[0] + ((c & 1) ? ext[0] : -ext[0]);
    const double y = e.centre[1] + ((c & 2) ? ext[1] : -ext[1]);
    double z = e.centre[2] + ((c & 4) ? ext[2] : -ext[2]);
    if (!cam.tilted()) z = std::min(z, cam.height - 0.05);
    const cv::Point2d q = cam.project(x, y, z);
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  }
  return {x0, y0, x1, y1};
}

namespace {

// The colour of an ellipsoid at the local point y (unit sphere coordinates: y[0] forward, y[1]
// left, y[2] up for body-aligned parts).
cv::Vec3f texture(const Ellipsoid& e, const double* y) {
  switch (e.part) {
    case Part::Head: {
      if (e.hat == 1 && y[2] > 0.05) return e.colour3;
      if (e.hat == 2 && y[2] > 0.25) return e.colour3;
      const bool face = y[0] > 0.35 && y[2] < 0.5;
      if (face) return e.colour2;
      if (e.bald) return (y[2] < 0.15 && y[0] < 0.2) ? e.colour : e.colour2;
      return e.colour;
    }
    case Part::Torso:
      if (e.pattern == 1) {
        const double f = (y[2] + 1) * e.stripes * 0.5;
        return (f - std::floor(f)) < 0.5 ? e.colour : e.colour2;
      }
      if (e.pattern == 2 && y[0] > 0.5 && std::abs(y[1]) < 0.3) return e.colour2;
      return e.colour;
    case Part::Hips:
      return y[2] > 0.45 ? e.colour2 : e.colour;
    default:
      return e.colour;
  }
}

}  // namespace

// Ray casting: the ray through pixel (u, v) from the camera centre C is C + t D (Camera::ray;
// looking straight down D = ((u - u0) / f, -(v - v0) / f, -1)). In the ellipsoid's unit-sphere
// coordinates (y = M^-1 (X - centre), M^-1 rows axis_i / semi_i) the ray is o + t d, d linear in
// (u, v), and hits where |o + t d| = 1. The closest approach of the ray to the centre, dmin, gives
// the anti-aliased edge (coverage from the distance to the silhouette, in pixels).
void draw_ellipsoid(const Camera& cam, const Light& light, const Ellipsoid& e, Canvas& canvas) {
  cv::Vec4d box = ellipsoid_image_box(cam, e);
  // Far outside the image (a tilted camera's corner behind it) is as good as its border, and
  // keeps the casts to int defined.
  for (int k = 0; k < 4; ++k)
    box[k] =
        std::clamp(box[k], -4.0, static_cast<double>((k % 2 ? cam.image_height : cam.width) + 4));
  const int ux0 = std::max(0, static_cast<int>(std::floor(box[0])) - 1);
  const int uy0 = std::max(0, static_cast<int>(std::floor(box[1])) - 1);
  const int ux1 = std::min(cam.width - 1, static_cast<int>(std::ceil(box[2])) + 1);
  const int uy1 = std::min(cam.image_height - 1, static_cast<int>(std::ceil(box[3])) + 1);
  if (ux0 > ux1 || uy0 > uy1) return;

  double r[3][3];  // rows of M^-1
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r[i][k] = e.axis[i][k] / e.semi[i];
  const cv::Vec3d oc = cv::Vec3d(cam.cx, cam.cy, cam.height) - e.centre;
  // The ray D(u, v) = right u / f + down v / f + (axis - right u0 / f - down v0 / f), in the
  // ellipsoid's unit-sphere coordinates: d = da u + db v + dc.
  const cv::Vec3d down = cam.down(), axis = cam.axis();
  double o[3], da[3], db[3], dc[3];
  for (int i = 0; i < 3; ++i) {
    o[i] = r[i][0] * oc[0] + r[i][1] * oc[1] + r[i][2] * oc[2];
    da[i] = r[i][0] / cam.focal;
    db[i] = (r[i][0] * down[0] + r[i][1] * down[1] + r[i][2] * down[2]) / cam.focal;
    dc[i] =
        r[i][0] * axis[0] + r[i][1] * axis[1] + r[i][2] * axis[2] - da[i] * cam.u0 - db[i] * cam.v0;
  }
  const double oo = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
  const double min_semi = std::min({e.semi[0], e.semi[1], e.semi[2]});
  const double centre_depth = cam.depth(e.centre[0], e.centre[1], e.centre[2]);
  if (centre_depth < 0.05) return;  // behind the camera
  const double K = std::max(0.5, cam.focal * min_semi / centre_depth);
  const double lim2 = (1 + 0.5 / K) * (1 + 0.5 / K);
  const double inner2 = (1 - 0.5 / K) * (1 - 0.5 / K);
  float rf[3][3];
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) rf[i][k] = static_cast<float>(r[i][k]);
  const auto lx = static_cast<float>(light.to_light[0]), ly = static_cast<float>(light.to_light[1]),
             lz = static_cast<float>(light.to_light[2]);
  const auto amb = static_cast<float>(light.ambient), dif = static_cast<float>(light.diffuse);
  const auto person = static_cast<size_t>(e.label - 1);
  cv::Vec4i& hb = canvas.hit_box[person];

  // Per row, the rays d(u) = da u + rb meet the inflated ellipsoid where
  // (o.d)^2 > (oo - lim2) (d.d): a quadratic in u, positive between its roots.
  const double kq = oo - lim2;
  const double oa = o[0] * da[0] + o[1] * da[1] + o[2] * da[2];
  const double aa = da[0] * da[0] + da[1] * da[1] + da[2] * da[2];
  for (int v = uy0; v <= uy1; ++v) {
    auto* px = canvas.bgr.ptr<uint8_t>(v);
    auto* dp = canvas.depth.ptr<float>(v);
    auto* lp = canvas.labels.ptr<uint16_t>(v);
    const double rb0 = db[0] * v + dc[0], rb1 = db[1] * v + dc[1], rb2 = db[2] * v + dc[2];
    int u_lo = ux0, u_hi = ux1;
    if (kq > 0) {
      const double ob = o[0] * rb0 + o[1] * rb1 + o[2] * rb2;
      const double ab = da[0] * rb0 + da[1] * rb1 + da[2] * rb2;
      const double bb = rb0 * rb0 + rb1 * rb1 + rb2 * rb2;
      const double qa = oa * oa - kq * aa, qb = 2 * (oa * ob - kq * ab), qc = ob * ob - kq * bb;
      if (qa < 0) {
        const double disc = qb * qb - 4 * qa * qc;
        if (disc < 0) continue;
        const double sq = std::sqrt(disc);
        const double r1 = (-qb + sq) / (2 * qa), r2 = (-qb - sq) / (2 * qa);
        u_lo = std::max(ux0, static_cast<int>(std::floor(std::min(r1, r2))) - 1);
        u_hi = std::min(ux1, static_cast<int>(std::ceil(std::max(r1, r2))) + 1);
      }
    }
    for (int u = u_lo; u <= u_hi; ++u) {
      const double d0 = da[0] * u + rb0, d1 = da[1] * u + rb1, d2 = da[2] * u + rb2;
      const double dd = d0 * d0 + d1 * d1 + d2 * d2;
      const double od = o[0] * d0 + o[1] * d1 + o[2] * d2;
      const double cross = oo * dd - od * od;  // dmin^2 * dd
      if (cross >= lim2 * dd || od >= 0) continue;
      const double inv_dd = 1 / dd;
      const double dmin2 = cross * inv_dd;
      double alpha = 1;
      double t;
      if (dmin2 < 1) {
        t = (-od - std::sqrt(dd * (1 - dmin2))) * inv_dd;
        if (dmin2 > inner2) alpha = std::min(1.0, 0.5 + (1 - std::sqrt(dmin2)) * K);
      } else {
        t = -od * inv_dd;
        alpha = 0.5 - (std::sqrt(dmin2) - 1) * K;
      }
      if (alpha <= 0.004) continue;
      const auto tf = static_cast<float>(t);
      if (tf >= dp[u]) continue;
      double y[3] = {o[0] + t * d0, o[1] + t * d1, o[2] + t * d2};
      if (dmin2 > 1) {
        const double inv = 1 / std::sqrt(dmin2);
        y[0] *= inv, y[1] *= inv, y[2] *= inv;
      }
      // Normal: M^-T y, in the floor frame; shading in float.
      const auto y0 = static_cast<float>(y[0]), y1 = static_cast<float>(y[1]),
                 y2 = static_cast<float>(y[2]);
      float nx = rf[0][0] * y0 + rf[1][0] * y1 + rf[2][0] * y2;
      float ny = rf[0][1] * y0 + rf[1][1] * y1 + rf[2][1] * y2;
      float nz = rf[0][2] * y0 + rf[1][2] * y1 + rf[2][2] * y2;
      const float inv_n = fast_inv_sqrt(nx * nx + ny * ny + nz * nz);
      nx *= inv_n, ny *= inv_n, nz *= inv_n;
      const float lambert = std::max(0.f, nx * lx + ny * ly + nz * lz);
      const float shade = amb * (0.7f + 0.3f * nz) + dif * lambert;
      const cv::Vec3f c = texture(e, y);
      uint8_t* q = px + 3 * u;
      if (alpha >= 1) {
        for (int ch = 0; ch < 3; ++ch) q[ch] = to_u8f(c[ch] * shade);
      } else {
        const auto a = static_cast<float>(alpha);
        for (int ch = 0; ch < 3; ++ch) q[ch] = to_u8f(q[ch] + (c[ch] * shade - q[ch]) * a);
      }
      if (alpha >= 0.5) {
        dp[u] = tf;
        lp[u] = e.label;
        hb[0] = std::min(hb[0], u), hb[1] = std::min(hb[1], v);
        hb[2] = std::max(hb[2], u), hb[3] = std::max(hb[3], v);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Gain in 1.7 fixed point (128 = 1, at most 255/128) so that pixel * gain fits 16 bits and the
// loop vectorises; noise from the tile at a random offset (per frame), saturated to 0..255.
void apply_gain_and_noise(cv::Mat& bgr, double base, double gradient, cv::Point2d gradient_dir,
                          const cv::Mat& noise_tile, int offset_x, int offset_y) {
  const int w3 = bgr.cols * 3;
  const bool uniform = gradient == 0;
  const int gq = static_cast<int>(std::clamp(std::lround(base * 128), 0L, 255L));
  if (uniform && gq == 128 && noise_tile.empty()) return;
  std::vector<uint16_t> row_gain(static_cast<size_t>(w3), static_cast<uint16_t>(gq));
  std::vector<int8_t> zeros;
  if (noise_tile.empty()) zeros.assign(static_cast<size_t>(w3), 0);
  for (int v = 0; v < bgr.rows; ++v) {
    uint8_t* p = bgr.ptr<uint8_t>(v);
    const int8_t* nz = noise_tile.empty()
                           ? zeros.data()
                           : noise_tile.ptr<int8_t>((v + offset_y) % noise_tile.rows) + offset_x;
    if (!uniform) {
      const auto gy =
          static_cast<float>((static_cast<double>(v) / bgr.rows - 0.5) * gradient_dir.y);
      const auto gxs = static_cast<float>(gradient_dir.x / bgr.cols);
      const auto b128 = static_cast<float>(base * 128), gr = static_cast<float>(gradient);
      for (int u = 0; u < bgr.cols; ++u) {
        const float gx = static_cast<float>(u) * gxs - 0.5f * static_cast<float>(gradient_dir.x);
        const float g = b128 * (1 + gr * (gx + gy)) + 0.5f;
        const auto q = static_cast<uint16_t>(std::clamp(static_cast<int>(g), 0, 255));
        row_gain[3 * u] = row_gain[3 * u + 1] = row_gain[3 * u + 2] = q;
      }
    }
    const uint16_t* g = row_gain.data();
    for (int i = 0; i < w3; ++i) {
      const int scaled = (p[i] * g[i] + 64) >> 7;
      const int val = scaled + nz[i];
      p[i] = static_cast<uint8_t>(val < 0 ? 0 : (val > 255 ? 255 : val));
    }
  }
}

}  // namespace throng::vision::synth
