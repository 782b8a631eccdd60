// Camera maths (no GL): fit, pan, zoom at a point, follow, the visible rectangle.

#include <gtest/gtest.h>

#include <cmath>

#include "throng/render/camera.hpp"

namespace throng::render {
namespace {

FloorPlan plaza() {
  FloorPlan plan;
  plan.max_x = 40;
  plan.max_y = 30;
  return plan;
}

TEST(RenderCamera, FitCentresThePlanOnTheTighterAxis) {
  const View2D v = fit_view(plaza(), 1280, 720, 0.04f);
  EXPECT_FLOAT_EQ(v.center_x, 20);
  EXPECT_FLOAT_EQ(v.center_y, 15);
  EXPECT_EQ(v.width, 1280);
  EXPECT_EQ(v.height, 720);
  // 30 m over 92% of 720 px (height is the tighter side for a 4:3 plan in 16:9).
  EXPECT_NEAR(v.px_per_m, 720 * 0.92 / 30, 1e-4);
  // The plan's corners: inside the framebuffer, the top and bottom 4% from the edges.
  const Pixel top_left = world_to_pixel(v, 0, 30);
  const Pixel bottom_right = world_to_pixel(v, 40, 0);
  EXPECT_NEAR(top_left.y, 0.04 * 720, 1e-3);
  EXPECT_NEAR(bottom_right.y, 720 - 0.04 * 720, 1e-3);
  EXPECT_GT(top_left.x, 0.04f * 1280);
  EXPECT_NEAR(top_left.x + bottom_right.x, 1280, 1e-3);  // centred
  // A tall framebuffer: width is the tighter side.
  const View2D tall = fit_view(plaza(), 400, 900, 0.0f);
  EXPECT_NEAR(tall.px_per_m, 10.0, 1e-5);
  EXPECT_NEAR(world_to_pixel(tall, 0, 15).x, 0, 1e-3);
  EXPECT_NEAR(world_to_pixel(tall, 40, 15).x, 400, 1e-3);
}

TEST(RenderCamera, FitBesideAPanelKeepsTheFloorClearOfItWhereThereIsRoom) {
  // 1280x720: the floor is 883 px wide at the plain fit, with 397 px to spare.
  const View2D full = fit_view(plaza(), 1280, 720);
  const View2D side = fit_view_beside(plaza(), 1280, 720, 370);
  EXPECT_EQ(side.width, 1280);
  EXPECT_GE(world_to_pixel(side, 0, 15).x, 370.0f);    // the floor starts right of the panel
  EXPECT_LE(world_to_pixel(side, 40, 15).x, 1280.0f);  // and still ends inside
  EXPECT_GE(side.px_per_m, 0.85f * full.px_per_m);
  EXPECT_LE(side.px_per_m, full.px_per_m);
  // Centred in the strip right of the panel.
  EXPECT_NEAR(world_to_pixel(side, 0, 15).x - 370, 1280 - world_to_pixel(side, 40, 15).x, 1e-2);
  // 640x360 with the same panel: the floor would shrink to less than half; it stays fitted to
  // the whole framebuffer (the panel overlaps it).
  const View2D small = fit_view_beside(plaza(), 640, 360, 370);
  const View2D small_full = fit_view(plaza(), 640, 360);
  EXPECT_FLOAT_EQ(small.px_per_m, small_full.px_per_m);
  EXPECT_FLOAT_EQ(small.center_x, small_full.center_x);
  // No panel: the plain fit.
  EXPECT_FLOAT_EQ(fit_view_beside(plaza(), 1280, 720, 0).center_x, full.center_x);
}

TEST(RenderCamera, FitOfAnEmptyOrBadPlanIsUsable) {
  FloorPlan empty;
  const View2D v = fit_view(empty, 640, 480);
  EXPECT_FLOAT_EQ(v.px_per_m, 10);
  EXPECT_FLOAT_EQ(v.center_x, 0);
  FloorPlan nan = plaza();
  nan.max_x = NAN;
  const View2D w = fit_view(nan, 640, 480);
  EXPECT_TRUE(std::isfinite(w.center_x));
  EXPECT_TRUE(std::isfinite(w.px_per_m));
  // A zero-sized framebuffer is treated as 1x1.
  EXPECT_EQ(fit_view(plaza(), 0, -5).width, 1);
}

TEST(RenderCamera, PixelAndWorldAreInverse) {
  View2D v = fit_view(plaza(), 1280, 720);
  v.center_x = 3.5f;
  v.px_per_m = 37;
  for (const auto& [x, y] : {std::pair{0.0f, 0.0f}, {12.5f, -3.0f}, {40.0f, 30.0f}}) {
    const Pixel p = world_to_pixel(v, x, y);
    const Pixel w = pixel_to_world(v, p.x, p.y);
    EXPECT_NEAR(w.x, x, 1e-4);
    EXPECT_NEAR(w.y, y, 1e-4);
  }
  // North is up: a larger y is a smaller pixel row.
  EXPECT_LT(world_to_pixel(v, 0, 10).y, world_to_pixel(v, 0, 0).y);
}

TEST(RenderCamera, PanMovesTheWorldWithTheCursor) {
  View2D v = fit_view(plaza(), 1280, 720);
  const Pixel grabbed = pixel_to_world(v, 300, 200);
  pan_view(v, 50, -30);
  const Pixel now = world_to_pixel(v, grabbed.x, grabbed.y);
  EXPECT_NEAR(now.x, 350, 1e-3);
  EXPECT_NEAR(now.y, 170, 1e-3);
  const float scale = v.px_per_m;
  pan_view(v, -50, 30);
  EXPECT_FLOAT_EQ(v.px_per_m, scale);
  EXPECT_NEAR(v.center_x, 20, 1e-4);
  EXPECT_NEAR(v.center_y, 15, 1e-4);
}

TEST(RenderCamera, ZoomKeepsThePointUnderTheCursor) {
  View2D v = fit_view(plaza(), 1280, 720);
  const float scale = v.px_per_m;
  for (const float factor : {2.0f, 0.5f, 1.25f, 3.0f}) {
    const Pixel anchor = pixel_to_world(v, 1000, 100);
    zoom_view(v, factor, 1000, 100);
    const Pixel p = world_to_pixel(v, anchor.x, anchor.y);
    EXPECT_NEAR(p.x, 1000, 1e-2);
    EXPECT_NEAR(p.y, 100, 1e-2);
  }
  EXPECT_NEAR(v.px_per_m, scale * 2 * 0.5 * 1.25 * 3, 1e-3);
  // Clamped at the limits, bad factors ignored.
  zoom_view(v, 1e9f, 0, 0);
  EXPECT_FLOAT_EQ(v.px_per_m, kMaxPxPerM);
  zoom_view(v, 1e-12f, 0, 0);
  EXPECT_FLOAT_EQ(v.px_per_m, kMinPxPerM);
  const View2D before = v;
  zoom_view(v, 0, 10, 10);
  zoom_view(v, -2, 10, 10);
  zoom_view(v, NAN, 10, 10);
  EXPECT_FLOAT_EQ(v.px_per_m, before.px_per_m);
  EXPECT_FLOAT_EQ(v.center_x, before.center_x);
}

TEST(RenderCamera, VisibleRectIsTheFramebuffer) {
  View2D v;
  v.center_x = 10;
  v.center_y = 5;
  v.px_per_m = 20;
  v.width = 800;
  v.height = 400;
  const WorldRect r = visible_rect(v);
  EXPECT_FLOAT_EQ(r.min_x, 10 - 20);
  EXPECT_FLOAT_EQ(r.max_x, 10 + 20);
  EXPECT_FLOAT_EQ(r.min_y, 5 - 10);
  EXPECT_FLOAT_EQ(r.max_y, 5 + 10);
  // Its corners are the framebuffer's.
  const Pixel tl = world_to_pixel(v, r.min_x, r.max_y);
  const Pixel br = world_to_pixel(v, r.max_x, r.min_y);
  EXPECT_NEAR(tl.x, 0, 1e-3);
  EXPECT_NEAR(tl.y, 0, 1e-3);
  EXPECT_NEAR(br.x, 800, 1e-3);
  EXPECT_NEAR(br.y, 400, 1e-3);
  // Fitting shows the whole plan.
  const WorldRect fit = visible_rect(fit_view(plaza(), 400, 900));
  EXPECT_LE(fit.min_x, 0);
  EXPECT_LE(fit.min_y, 0);
  EXPECT_GE(fit.max_x, 40);
  EXPECT_GE(fit.max_y, 30);
}

TEST(RenderCamera, FollowEasesAndIsFrameRateIndependent) {
  View2D a;
  a.center_x = 0;
  a.center_y = 0;
  View2D b = a;
  // One time constant covers 1 - 1/e of the way.
  follow_view(a, 10, -4, 0.3f, 0.3f);
  EXPECT_NEAR(a.center_x, 10 * (1 - std::exp(-1.0)), 1e-4);
  EXPECT_NEAR(a.center_y, -4 * (1 - std::exp(-1.0)), 1e-4);
  // Ten steps of a tenth: the same place.
  for (int i = 0; i < 10; ++i) follow_view(b, 10, -4, 0.03f, 0.3f);
  EXPECT_NEAR(b.center_x, a.center_x, 1e-4);
  EXPECT_NEAR(b.center_y, a.center_y, 1e-4);
  // No time, no move; no time constant, a jump; bad targets ignored.
  View2D c;
  follow_view(c, 5, 5, 0, 0.3f);
  EXPECT_FLOAT_EQ(c.center_x, 0);
  follow_view(c, 5, 6, 0.016f, 0);
  EXPECT_FLOAT_EQ(c.center_x, 5);
  EXPECT_FLOAT_EQ(c.center_y, 6);
  follow_view(c, NAN, 1, 1, 0.3f);
  EXPECT_FLOAT_EQ(c.center_x, 5);
  // Converges.
  for (int i = 0; i < 1000; ++i) follow_view(c, -3, 2, 1.0f / 60, 0.3f);
  EXPECT_NEAR(c.center_x, -3, 1e-3);
  EXPECT_NEAR(c.center_y, 2, 1e-3);
}

}  // namespace
}  // namespace throng::render
