// throng-client's camera from frame to frame: fitted until the user acts, kept after a pan or
// zoom (also across a resize), following a target when asked (closer than the fit).

#include <gtest/gtest.h>

#include "camera_control.hpp"

namespace {

using namespace throng;
using client_app::CameraControl;

render::FloorPlan plan() {
  render::FloorPlan p;
  p.min_x = 0;
  p.min_y = 0;
  p.max_x = 40;
  p.max_y = 20;
  return p;
}

TEST(ClientAppCamera, FitsUntilTheUserPansThenStays) {
  const auto p = plan();
  CameraControl c(800, 400);
  c.update(&p, nullptr, 0.016f);
  EXPECT_NEAR(c.view().center_x, 20, 1e-3);
  EXPECT_NEAR(c.view().center_y, 10, 1e-3);
  const float fitted = c.view().px_per_m;
  EXPECT_GT(fitted, 0);
  c.resize(1600, 800);  // still fitted: follows the new size
  c.update(&p, nullptr, 0.016f);
  EXPECT_NEAR(c.view().px_per_m, 2 * fitted, 0.05f * fitted);
  c.pan(100, 0);
  c.update(&p, nullptr, 0.016f);
  const auto moved = c.view();
  EXPECT_LT(moved.center_x, 20);  // dragged right: the world moved right, the centre west
  c.resize(800, 400);
  c.update(&p, nullptr, 0.016f);
  EXPECT_FLOAT_EQ(c.view().center_x, moved.center_x);
  EXPECT_FLOAT_EQ(c.view().px_per_m, moved.px_per_m);
  EXPECT_EQ(c.view().width, 800);
  c.fit();
  c.update(&p, nullptr, 0.016f);
  EXPECT_NEAR(c.view().center_x, 20, 1e-3);
}

// The fitted floor moves right of the HUD panel; the inset only grows, so the floor does not
// shift back and forth as the panel's numbers change width.
TEST(ClientAppCamera, FittedFloorKeepsClearOfTheHudPanel) {
  auto p = plan();
  p.max_y = 30;  // 40 x 30 m in 16:9: room at the sides
  CameraControl c(1280, 720);
  c.update(&p, nullptr, 0.016f);
  const float centred_left = render::world_to_pixel(c.view(), 0, 10).x;
  c.set_left_inset(300);
  c.update(&p, nullptr, 0.016f);
  const float left = render::world_to_pixel(c.view(), 0, 10).x;
  EXPECT_LT(centred_left, 300.0f);
  EXPECT_GE(left, 300.0f);
  c.set_left_inset(250);  // narrower numbers next frame: the floor stays
  c.update(&p, nullptr, 0.016f);
  EXPECT_FLOAT_EQ(render::world_to_pixel(c.view(), 0, 10).x, left);
  EXPECT_FLOAT_EQ(c.left_inset(), 306.0f);
}

TEST(ClientAppCamera, ZoomInAndOut) {
  const auto p = plan();
  CameraControl c(800, 400);
  c.update(&p, nullptr, 0);
  const float fitted = c.view().px_per_m;
  c.zoom(2, 400, 200);
  c.update(&p, nullptr, 0);
  EXPECT_NEAR(c.view().px_per_m, fitted * CameraControl::kZoomPerStep * CameraControl::kZoomPerStep,
              1e-3f * fitted);
  c.zoom(-2, 400, 200);
  EXPECT_NEAR(c.view().px_per_m, fitted, 1e-3f * fitted);
}

TEST(ClientAppCamera, FollowsATargetCloserThanTheFit) {
  const auto p = plan();
  CameraControl c(800, 400);
  c.set_follow(true);
  c.update(&p, nullptr, 0.016f);  // no target yet: zoomed in on the middle
  const float fitted = render::fit_view(p, 800, 400).px_per_m;
  EXPECT_NEAR(c.view().px_per_m, fitted * CameraControl::kFollowZoom, 1e-3f * fitted);
  render::AgentInstance target;
  target.x = 35;
  target.y = 15;
  for (int i = 0; i < 200; ++i) c.update(&p, &target, 0.016f);  // 3.2 s of easing
  EXPECT_NEAR(c.view().center_x, 35, 0.05f);
  EXPECT_NEAR(c.view().center_y, 15, 0.05f);
  c.pan(50, 0);  // dragging away stops following
  EXPECT_FALSE(c.following());
  const float x = c.view().center_x;
  target.x = 5;
  c.update(&p, &target, 1.0f);
  EXPECT_FLOAT_EQ(c.view().center_x, x);
}

}  // namespace
