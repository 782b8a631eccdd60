#include "camera_control.hpp"

#include <cmath>

namespace throng::client_app {

CameraControl::CameraControl(int width, int height) {
  view_.width = width;
  view_.height = height;
}

void CameraControl::resize(int width, int height) {
  view_.width = width;
  view_.height = height;
}

void CameraControl::pan(float dx_px, float dy_px) {
  if (dx_px == 0 && dy_px == 0) return;
  auto_fit_ = false;
  follow_ = false;  // dragging away from the target means: stop following
  render::pan_view(view_, dx_px, dy_px);
}

void CameraControl::zoom(float steps, float at_x_px, float at_y_px) {
  if (steps == 0 || !std::isfinite(steps)) return;
  auto_fit_ = false;
  // Following keeps the target centred, so zoom about the centre then.
  if (follow_) {
    at_x_px = static_cast<float>(view_.width) / 2;
    at_y_px = static_cast<float>(view_.height) / 2;
  }
  render::zoom_view(view_, std::pow(kZoomPerStep, steps), at_x_px, at_y_px);
}

void CameraControl::fit() {
  auto_fit_ = true;
  follow_ = false;
}

void CameraControl::set_left_inset(float px) {
  // A few pixels of air between the panel and the floor.
  if (std::isfinite(px) && px > 0) inset_px_ = std::max(inset_px_, px + 6.0f);
}

void CameraControl::set_follow(bool on) {
  if (on && !follow_ && auto_fit_) zoom_for_follow_ = true;
  follow_ = on;
}

void CameraControl::update(const render::FloorPlan* plan, const render::AgentInstance* target,
                           float dt_s) {
  if (plan != nullptr && (auto_fit_ || zoom_for_follow_)) {
    const auto fitted = render::fit_view_beside(*plan, view_.width, view_.height, inset_px_);
    if (auto_fit_) view_ = fitted;
    if (zoom_for_follow_) {
      view_.px_per_m = fitted.px_per_m * kFollowZoom;
      auto_fit_ = false;
      zoom_for_follow_ = false;
      if (target != nullptr) {  // start on the target rather than gliding in from the middle
        view_.center_x = target->x;
        view_.center_y = target->y;
      }
    }
  }
  if (follow_ && target != nullptr && !zoom_for_follow_) {
    render::follow_view(view_, target->x, target->y, dt_s);
  }
}

}  // namespace throng::client_app
