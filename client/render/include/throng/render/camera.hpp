#pragma once
// Camera maths for View2D (frame.hpp), no GL. Pixels: (0,0) is the framebuffer's top-left
// corner, y grows down; world: metres, y grows up (north). One scale for both axes, so a
// circle stays a circle whatever the framebuffer's aspect ratio.
//
//   px = (x - center_x) * px_per_m + width / 2
//   py = height / 2 - (y - center_y) * px_per_m

#include "throng/render/frame.hpp"

namespace throng::render {

// Scales bounds to the limits below.
inline constexpr float kMinPxPerM = 0.01f;
inline constexpr float kMaxPxPerM = 10000.0f;

// The whole floor plan's bounds in view, centred, with `margin` (fraction of the framebuffer,
// 0..0.45) on the tighter side. An empty plan gives its centre at 10 px/m.
View2D fit_view(const FloorPlan& plan, int width, int height, float margin = 0.04f);
// fit_view into the part of the framebuffer right of `inset_px` (a HUD panel at the left), so
// the panel covers no floor, when the floor is no smaller there than `min_ratio` of fit_view's
// scale; fit_view otherwise (the panel overlaps the floor rather than the floor shrinking).
View2D fit_view_beside(const FloorPlan& plan, int width, int height, float inset_px,
                       float margin = 0.04f, float min_ratio = 0.85f);
// A mouse drag by (dx, dy) pixels: the world moves along with the cursor.
void pan_view(View2D& view, float dx_px, float dy_px);
// Multiplies the scale by `factor` (> 0; clamped to kMinPxPerM..kMaxPxPerM) keeping the world
// point under pixel (at_x, at_y) where it is.
void zoom_view(View2D& view, float factor, float at_x_px, float at_y_px);
// Eases the centre towards (x, y): after dt_s it has covered 1 - exp(-dt/time_constant) of the
// way (time_constant_s <= 0: jumps there). Frame-rate independent.
void follow_view(View2D& view, float x, float y, float dt_s, float time_constant_s = 0.3f);

struct WorldRect {
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};
// The world rectangle the framebuffer shows (the client sends it as its viewport).
WorldRect visible_rect(const View2D& view);

struct Pixel {
  float x = 0, y = 0;
};
Pixel world_to_pixel(const View2D& view, float x, float y);
// The inverse: the world point (m) at a framebuffer pixel.
Pixel pixel_to_world(const View2D& view, float x_px, float y_px);

}  // namespace throng::render
