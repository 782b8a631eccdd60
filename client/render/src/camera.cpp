#include "throng/render/camera.hpp"

#include <algorithm>
#include <cmath>

namespace throng::render {
namespace {

float clamp_scale(float s) {
  if (!std::isfinite(s)) return kMaxPxPerM;
  return std::clamp(s, kMinPxPerM, kMaxPxPerM);
}

}  // namespace

View2D fit_view(const FloorPlan& plan, int width, int height, float margin) {
  View2D view;
  view.width = std::max(width, 1);
  view.height = std::max(height, 1);
  view.center_x = 0.5f * (plan.min_x + plan.max_x);
  view.center_y = 0.5f * (plan.min_y + plan.max_y);
  const float span_x = plan.max_x - plan.min_x, span_y = plan.max_y - plan.min_y;
  if (!(span_x > 0 && span_y > 0) || !std::isfinite(view.center_x) ||
      !std::isfinite(view.center_y)) {
    if (!std::isfinite(view.center_x) || !std::isfinite(view.center_y))
      view.center_x = view.center_y = 0;
    view.px_per_m = 10;
    return view;
  }
  const float keep = 1.0f - 2.0f * std::clamp(margin, 0.0f, 0.45f);
  const float sx = static_cast<float>(view.width) * keep / span_x;
  const float sy = static_cast<float>(view.height) * keep / span_y;
  view.px_per_m = clamp_scale(std::min(sx, sy));
  return view;
}

View2D fit_view_beside(const FloorPlan& plan, int width, int height, float inset_px, float margin,
                       float min_ratio) {
  const View2D full = fit_view(plan, width, height, margin);
  const int strip = width - static_cast<int>(std::ceil(inset_px));
  if (!(inset_px > 0) || strip < 1) return full;
  View2D side = fit_view(plan, strip, height, margin);
  if (side.px_per_m < min_ratio * full.px_per_m) return full;
  // The plan's centre goes to the strip's centre, inset/2 right of the framebuffer's.
  side.width = full.width;
  side.center_x -= 0.5f * inset_px / side.px_per_m;
  return side;
}

void pan_view(View2D& view, float dx_px, float dy_px) {
  // The world follows the cursor: dragging right moves the centre west; pixels grow down and
  // the world grows up, so dragging down moves the centre north.
  view.center_x -= dx_px / view.px_per_m;
  view.center_y += dy_px / view.px_per_m;
}

void zoom_view(View2D& view, float factor, float at_x_px, float at_y_px) {
  if (!(factor > 0) || !std::isfinite(factor)) return;
  const Pixel anchor = pixel_to_world(view, at_x_px, at_y_px);
  view.px_per_m = clamp_scale(view.px_per_m * factor);
  // Put the anchor back under the same pixel at the new scale.
  view.center_x = anchor.x - (at_x_px - 0.5f * static_cast<float>(view.width)) / view.px_per_m;
  view.center_y = anchor.y + (at_y_px - 0.5f * static_cast<float>(view.height)) / view.px_per_m;
}

void follow_view(View2D& view, float x, float y, float dt_s, float time_constant_s) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  float a = 1.0f;
  if (time_constant_s > 0) {
    if (!(dt_s > 0)) return;
    a = 1.0f - std::exp(-dt_s / time_constant_s);
  }
  view.center_x += (x - view.center_x) * a;
  view.center_y += (y - view.center_y) * a;
}

WorldRect visible_rect(const View2D& view) {
  const float half_w = 0.5f * static_cast<float>(view.width) / view.px_per_m;
  const float half_h = 0.5f * static_cast<float>(view.height) / view.px_per_m;
  return {view.center_x - half_w, view.center_y - half_h, view.center_x + half_w,
          view.center_y + half_h};
}

Pixel world_to_pixel(const View2D& view, float x, float y) {
  return {(x - view.center_x) * view.px_per_m + 0.5f * static_cast<float>(view.width),
          0.5f * static_cast<float>(view.height) - (y - view.center_y) * view.px_per_m};
}

Pixel pixel_to_world(const View2D& view, float x_px, float y_px) {
  return {view.center_x + (x_px - 0.5f * static_cast<float>(view.width)) / view.px_per_m,
          view.center_y - (y_px - 0.5f * static_cast<float>(view.height)) / view.px_per_m};
}

}  // namespace throng::render
