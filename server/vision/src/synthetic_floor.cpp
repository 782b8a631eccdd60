// The synthetic camera's floor (synthetic_internal.hpp): a function of the floor point seen
// through the camera, rendered once per seed.

#include <algorithm>
#include <cmath>
#include <vector>

#include "synthetic_internal.hpp"
#include "synthetic_texture.hpp"

namespace throng::vision::synth {

// ---------------------------------------------------------------------------------------------
// The floor: one of four styles (square tiles, two-tone large tiles, concrete with joints,
// brick pavers), with per-tile tone, low-frequency blotches, static grain, painted lines, a mat
// and a ring marking, and a mild lens vignette; or a zebra crossing (white bands on asphalt,
// nothing else). Everything is a function of the floor point, so the texture is that of a real
// floor seen through the camera; above the horizon a tilted camera sees a dim backdrop.
cv::Mat render_floor(const Camera& cam, uint64_t seed, bool zebra) {
  Rng rng(seed, 1);
  const int drawn = rng.below(4);
  const int style = zebra ? 4 : drawn;
  const uint64_t salt = rng.next();
  struct Palette {
    cv::Vec3d a, b;
  };
  const Palette palettes[4][3] = {
      {{{168, 170, 172}, {150, 152, 156}},
       {{150, 160, 165}, {132, 140, 146}},
       {{178, 176, 170}, {160, 158, 150}}},
      {{{140, 170, 190}, {118, 140, 160}},
       {{160, 160, 160}, {100, 100, 105}},
       {{120, 150, 170}, {150, 180, 200}}},
      {{{140, 142, 145}, {120, 122, 126}},
       {{128, 135, 140}, {110, 115, 118}},
       {{150, 150, 148}, {128, 128, 126}}},
      {{{70, 95, 150}, {60, 80, 130}},
       {{90, 110, 140}, {75, 95, 120}},
       {{100, 100, 110}, {85, 85, 95}}},
  };
  // A zebra floor draws the tile style's numbers too (its own are drawn after them) and
  // indexes the palettes by that style: there is no palette of a zebra.
  const Palette pal = palettes[drawn][rng.below(3)];
  const double tile = drawn == 0   ? rng.uniform(0.4, 0.6)
                      : drawn == 1 ? rng.uniform(0.6, 0.9)
                      : drawn == 2 ? rng.uniform(2.5, 4)
                                   : 0.2;
  const double grout = style == 2 ? 0.015 : 0.012;

  // Markings, in floor coordinates near the view.
  const cv::Vec4d view = cam.floor_view();
  const double vw = view[2] - view[0], vh = view[3] - view[1];
  struct Stripe {
    cv::Point2d p, n;  // a point and the unit normal
    double width;
    cv::Vec3d colour;
    double dash;  // 0: solid, else dash period (metres)
  };
  std::vector<Stripe> stripes;
  const int n_stripes = zebra ? 0 : rng.below(3);
  for (int i = 0; i < n_stripes; ++i) {
    const double ang = rng.uniform(0, M_PI);
    Stripe s;
    s.p = {view[0] + vw * rng.uniform(0.15, 0.85), view[1] + vh * rng.uniform(0.15, 0.85)};
    s.n = {std::cos(ang), std::sin(ang)};
    s.width = rng.uniform(0.06, 0.12);
    s.colour = rng.chance(0.5) ? cv::Vec3d(40, 195, 225) : cv::Vec3d(225, 228, 230);
    s.dash = rng.chance(0.4) ? rng.uniform(0.5, 1.0) : 0;
    stripes.push_back(s);
  }
  const bool has_mat = rng.chance(0.6) && !zebra;
  const cv::Point2d mat_c{view[0] + vw * rng.uniform(0.2, 0.8),
                          view[1] + vh * rng.uniform(0.2, 0.8)};
  const double mat_w = rng.uniform(1.0, 2.0), mat_h = rng.uniform(0.6, 1.2);
  const double mat_ang = rng.uniform(0, M_PI);
  const cv::Vec3d mat_colour = rng.chance(0.5) ? cv::Vec3d(55, 50, 60) : cv::Vec3d(40, 60, 90);
  const bool has_ring = rng.chance(0.5) && !zebra;
  const cv::Point2d ring_c{view[0] + vw * rng.uniform(0.2, 0.8),
                           view[1] + vh * rng.uniform(0.2, 0.8)};
  const double ring_r = rng.uniform(0.4, 1.0);
  const cv::Vec3d ring_colour(rng.uniform(30, 200), rng.uniform(30, 200), rng.uniform(30, 200));

  // Zebra: bands across floor y (people cross along it), asphalt between them.
  const double band = rng.uniform(0.45, 0.55), band_phase = rng.uniform(0, 2 * band);
  const cv::Vec3d asphalt(rng.uniform(55, 75), rng.uniform(55, 75), rng.uniform(58, 80));
  const cv::Vec3d paint(rng.uniform(215, 235), rng.uniform(220, 238), rng.uniform(220, 240));

  const double k_nadir = cam.height / cam.focal;  // metres per pixel on the floor, looking down
  const double rmax2 = cam.u0 * cam.u0 + cam.v0 * cam.v0;
  cv::Mat floor(cam.image_height, cam.width, CV_8UC3);
  for (int v = 0; v < cam.image_height; ++v) {
    auto* row = floor.ptr<uint8_t>(v);
    for (int u = 0; u < cam.width; ++u) {
      double x = cam.cx + (u - cam.u0) * k_nadir;
      double y = cam.cy - (v - cam.v0) * k_nadir;
      double k = k_nadir;
      const double du = u - cam.u0, dv = v - cam.v0;
      const double vignette = 1 - 0.16 * (du * du + dv * dv) / rmax2;
      const double grain = hash01(u, v, salt + 4) - 0.5;
      if (cam.tilted()) {
        const cv::Vec3d d = cam.ray(u, v);
        if (d[2] > -0.02) {  // at or above the horizon
          const double g = 70 + 20 * clamp01(d[2] * 4);
          for (int ch = 0; ch < 3; ++ch) row[3 * u + ch] = to_u8(g * vignette + 7 * grain);
          continue;
        }
        // The pixel's footprint on the floor: X = C + t D with t = H / -D_z, so dX/du =
        // (t / f) (right - D right_z / D_z) and dX/dv = (t / f) (down - D down_z / D_z);
        // right_z = 0, and the longer of the two sets the anti-aliasing width.
        const double t = cam.height / -d[2];
        x = cam.cx + t * d[0];
        y = cam.cy + t * d[1];
        const cv::Vec3d down = cam.down();
        const double sv = down[2] / d[2];
        const double stretch = std::hypot(down[0] - d[0] * sv, down[1] - d[1] * sv);
        k = t / cam.focal * std::max(1.0, stretch);
      }
      cv::Vec3d c;
      double grout_cover = 0;
      if (style == 4) {
        const double ph = std::fmod(y + band_phase, 2 * band);
        const double m = ph < 0 ? ph + 2 * band : ph;  // [0, 2 band): paint in [0, band)
        const double centre = std::abs(m - 0.5 * band) <= band ? m - 0.5 * band : m - 2.5 * band;
        c = lerp(asphalt, paint, line_cover(centre, band, k));
      } else if (style == 3) {  // running bond pavers, 2 * tile by tile
        const double by = y / tile;
        const double row_i = std::floor(by);
        const double bx = x / (2 * tile) + 0.5 * std::fmod(std::abs(row_i), 2.0);
        const double col_i = std::floor(bx);
        const double t = hash01(static_cast<int64_t>(col_i), static_cast<int64_t>(row_i), salt);
        c = lerp(pal.a, pal.b, t);
        const double ex = (0.5 - std::abs(bx - col_i - 0.5)) * 2 * tile;
        const double ey = (0.5 - std::abs(by - row_i - 0.5)) * tile;
        grout_cover = line_cover(std::min(ex, ey), grout * 2, k);
      } else {
        const double tx = x / tile, ty = y / tile;
        const double ix = std::floor(tx), iy = std::floor(ty);
        const double t = hash01(static_cast<int64_t>(ix), static_cast<int64_t>(iy), salt);
        if (style == 1) {
          const bool odd = (static_cast<int64_t>(ix) + static_cast<int64_t>(iy)) & 1;
          c = (odd ? pal.b : pal.a) * (0.96 + 0.08 * t);
        } else {
          c = lerp(pal.a, pal.b, 0.3 * t);
        }
        const double ex = std::min(tx - ix, 1 - (tx - ix)) * tile;
        const double ey = std::min(ty - iy, 1 - (ty - iy)) * tile;
        grout_cover = line_cover(std::min(ex, ey), grout * 2, k);
      }
      const double blotch = value_noise(x / 1.7, y / 1.7, salt + 1) - 0.5;
      const double fine = value_noise(x / 0.23, y / 0.23, salt + 2) - 0.5;
      c *= 1 + 0.14 * blotch + 0.07 * fine;
      c = lerp(c, c * 0.62, grout_cover);
      for (const Stripe& s : stripes) {
        const double d = (x - s.p.x) * s.n.x + (y - s.p.y) * s.n.y;
        double cover = line_cover(d, s.width, k);
        if (cover > 0 && s.dash > 0) {
          const double along = (x - s.p.x) * -s.n.y + (y - s.p.y) * s.n.x;
          const double f = along / s.dash - std::floor(along / s.dash);
          if (f > 0.6) cover = 0;
        }
        c = lerp(c, s.colour * (0.9 + 0.1 * (1 + fine)), cover * 0.9);
      }
      if (has_mat) {
        const double dx = x - mat_c.x, dy = y - mat_c.y;
        const double ax = dx * std::cos(mat_ang) + dy * std::sin(mat_ang);
        const double ay = -dx * std::sin(mat_ang) + dy * std::cos(mat_ang);
        const double inside = std::min(mat_w * 0.5 - std::abs(ax), mat_h * 0.5 - std::abs(ay));
        const double cover = clamp01(inside / k + 0.5);
        if (cover > 0) {
          const double weave =
              0.9 + 0.2 * hash01(std::lround(ax / 0.02), std::lround(ay / 0.02), salt + 3);
          c = lerp(c, mat_colour * weave, cover);
        }
      }
      if (has_ring) {
        const double d = std::hypot(x - ring_c.x, y - ring_c.y) - ring_r;
        c = lerp(c, ring_colour, line_cover(d, 0.07, k) * 0.85);
      }
      for (int ch = 0; ch < 3; ++ch) row[3 * u + ch] = to_u8(c[ch] * vignette + 7 * grain);
    }
  }
  return floor;
}

}  // namespace throng::vision::synth
