#pragma once
// Where the camera looks, from frame to frame: fitted to the floor plan until the user pans
// or zooms (then kept where they put it, also across resizes), eased towards the followed
// agent when following. Window input and headless --follow drive the same object. No GL.

#include "throng/render/camera.hpp"
#include "throng/render/frame.hpp"

namespace throng::client_app {

class CameraControl {
public:
  // Following starts this much closer than the fitted view (the whole floor is no follow).
  static constexpr float kFollowZoom = 3.0f;
  static constexpr float kZoomPerStep = 1.15f;  // one wheel step

  CameraControl(int width, int height);

  void resize(int width, int height);
  void pan(float dx_px, float dy_px);
  void zoom(float steps, float at_x_px, float at_y_px);
  void fit();  // back to the whole plan; follows no more
  void set_follow(bool on);
  [[nodiscard]] bool following() const { return follow_; }
  // The HUD panel's right edge (Renderer::hud_right_px): the fitted view keeps the floor clear
  // of it where there is room. Only grows, so the floor does not shift as the numbers in the
  // panel change width.
  void set_left_inset(float px);
  [[nodiscard]] float left_inset() const { return inset_px_; }
  // Once per frame. plan: null until the scene is known; target: the followed agent's
  // position, or null (the view stays).
  void update(const render::FloorPlan* plan, const render::AgentInstance* target, float dt_s);
  [[nodiscard]] const render::View2D& view() const { return view_; }

private:
  render::View2D view_;
  bool auto_fit_ = true;  // refit every frame (plan or size may change) until the user acts
  bool follow_ = false;
  bool zoom_for_follow_ = false;  // zoom in once the plan is known
  float inset_px_ = 0;
};

}  // namespace throng::client_app
