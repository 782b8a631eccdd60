#pragma once
// Shared by the headless render tests: a fixed floor plan, pixel access and colour distance.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "palette.hpp"
#include "throng/render/camera.hpp"
#include "throng/render/frame.hpp"
#include "throng/render/headless.hpp"
#include "throng/render/renderer.hpp"

namespace throng::render::test {

// The plaza's size: 40 m x 30 m, one team, one wall, a pen.
inline FloorPlan test_plan() {
  FloorPlan plan;
  plan.name = "test plaza";
  plan.max_x = 40;
  plan.max_y = 30;
  plan.walls = {{5, 25, 15, 25}};
  plan.zones = {{"capture: west pen", 1, 2, 6, 8}};
  plan.teams = {{1, "Orange", 0xE69F00}};
  return plan;
}

struct Rgb8 {
  int r = 0, g = 0, b = 0;
};

inline Rgb8 hex(uint32_t rgb) {
  return {static_cast<int>((rgb >> 16) & 0xFF), static_cast<int>((rgb >> 8) & 0xFF),
          static_cast<int>(rgb & 0xFF)};
}

// Largest per-channel difference.
inline int distance(Rgb8 a, Rgb8 b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

class Image {
public:
  Image(int width, int height, std::vector<uint8_t> rgb)
      : width_(width), height_(height), rgb_(std::move(rgb)) {}
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  // The pixel containing framebuffer point (x, y) (top-left origin).
  [[nodiscard]] Rgb8 at(float x, float y) const {
    const int ix = std::clamp(static_cast<int>(std::floor(x)), 0, width_ - 1);
    const int iy = std::clamp(static_cast<int>(std::floor(y)), 0, height_ - 1);
    const std::size_t i = (static_cast<std::size_t>(iy) * width_ + ix) * 3;
    return {rgb_[i], rgb_[i + 1], rgb_[i + 2]};
  }
  [[nodiscard]] Rgb8 at(Pixel p) const { return at(p.x, p.y); }
  [[nodiscard]] const std::vector<uint8_t>& rgb() const { return rgb_; }

private:
  int width_, height_;
  std::vector<uint8_t> rgb_;
};

// Draws `frame` into `ctx` and reads it back.
inline Image render(HeadlessContext& ctx, Renderer& renderer, const Frame& frame) {
  ctx.bind();
  renderer.draw(frame);
  std::vector<uint8_t> rgb;
  ctx.read_rgb(rgb);
  return Image(ctx.width(), ctx.height(), std::move(rgb));
}

inline AgentInstance agent(uint32_t id, float x, float y, AgentKind kind, uint8_t team = 0,
                           uint8_t flags = 0, uint8_t mark = 0, float heading = 0) {
  AgentInstance a;
  a.id = id;
  a.x = x;
  a.y = y;
  a.heading = heading;
  a.kind = static_cast<uint8_t>(kind);
  a.team = team;
  a.flags = flags;
  a.mark = mark;
  return a;
}

// Radius of an ordinary disc in pixels at this view (palette.hpp: metres with a minimum).
inline float disc_radius_px(const View2D& view) {
  return std::max(palette::kRadiusM * view.px_per_m, palette::kMinRadiusPx);
}

}  // namespace throng::render::test

#define EXPECT_COLOUR_NEAR(actual, expected, tolerance)                                          \
  do {                                                                                           \
    const auto a_ = (actual);                                                                    \
    const auto e_ = (expected);                                                                  \
    EXPECT_LE(::throng::render::test::distance(a_, e_), (tolerance))                             \
        << "pixel " << a_.r << "," << a_.g << "," << a_.b << " expected " << e_.r << "," << e_.g \
        << "," << e_.b;                                                                          \
  } while (0)
