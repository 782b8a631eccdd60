// The HUD panel top-left and the centred overlay: there when asked for, absent otherwise.

#include <gtest/gtest.h>

#include "render/render_support.hpp"

namespace throng::render::test {
namespace {

constexpr int kW = 1280, kH = 720;

// Pixels in [x0, x1) x [y0, y1) that differ from `rgb` by more than `tolerance`.
int differing(const Image& img, int x0, int y0, int x1, int y1, uint32_t rgb, int tolerance = 2) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      if (distance(img.at(static_cast<float>(x), static_cast<float>(y)), hex(rgb)) > tolerance) ++n;
  return n;
}

class RenderHud : public ::testing::Test {
protected:
  RenderHud() : ctx_(kW, kH, 0), plan_(test_plan()) {
    plan_.zones.clear();  // no zone names on the screen, only the HUD's text
    frame_.plan = &plan_;
    frame_.view = fit_view(plan_, kW, kH);
    frame_.hud.fps = 59.9f;
    frame_.hud.rtt_ms = 12.5f;
    frame_.hud.virtual_agents = 2000;
    frame_.hud.tracked_agents = 3;
    frame_.hud.mode = "installation";
    frame_.hud.scores = {{1, "Orange", 4}};
    frame_.hud.status = "streaming 127.0.0.1:7777";
    frame_.hud.lines = {"round 1 started"};
  }
  HeadlessContext ctx_;
  Renderer renderer_;
  FloorPlan plan_;
  Frame frame_;
};

TEST_F(RenderHud, PanelTopLeftWhenVisibleOnly) {
  // The panel's corner is left of the floor: background there without it.
  ASSERT_LT(world_to_pixel(frame_.view, 0, 30).x, 200.0f);
  frame_.hud.visible = true;
  const Image shown = render(ctx_, renderer_, frame_);
  EXPECT_GT(differing(shown, 12, 12, 180, 60, palette::kBackground), 1000);
  frame_.hud.visible = false;
  const Image hidden = render(ctx_, renderer_, frame_);
  EXPECT_EQ(differing(hidden, 12, 12, 180, 60, palette::kBackground), 0);
}

// The renderer says where the panel ends, so a camera can keep the floor clear of it: a
// column just right of that edge, at the panel's height, shows no text.
TEST_F(RenderHud, ReportsThePanelsRightEdge) {
  frame_.hud.visible = true;
  const Image shown = render(ctx_, renderer_, frame_);
  const float right = renderer_.hud_right_px();
  ASSERT_GT(right, 150.0f);
  ASSERT_LT(right, 640.0f);
  const int edge = static_cast<int>(right);
  EXPECT_GT(differing(shown, edge - 40, 12, edge - 4, 26, palette::kBackground), 0);
  EXPECT_EQ(differing(shown, edge + 2, 12, edge + 40, 26, palette::kBackground),
            0);  // above the floor
  frame_.hud.visible = false;
  render(ctx_, renderer_, frame_);
  EXPECT_EQ(renderer_.hud_right_px(), 0.0f);
}

TEST_F(RenderHud, FirstFrameAlreadyShowsThePanel) {
  // A single headless frame (a PNG of a snapshot) must have the HUD: ImGui hides a new
  // auto-sized window on its first frame unless laid out beforehand.
  frame_.hud.visible = true;
  const Image first = render(ctx_, renderer_, frame_);
  EXPECT_GT(differing(first, 12, 12, 180, 60, palette::kBackground), 1000);
}

TEST_F(RenderHud, OverlayCentredWhenSet) {
  frame_.hud.visible = false;
  const Image none = render(ctx_, renderer_, frame_);
  // The floor's middle, without agents: floor colour only.
  EXPECT_EQ(
      differing(none, kW / 2 - 150, kH / 2 - 20, kW / 2 + 150, kH / 2 + 20, palette::kFloor, 30),
      0);
  frame_.hud.overlay = "reconnecting\xE2\x80\xA6";
  const Image shown = render(ctx_, renderer_, frame_);
  int white = 0;
  for (int y = kH / 2 - 25; y < kH / 2 + 25; ++y)
    for (int x = kW / 2 - 200; x < kW / 2 + 200; ++x)
      if (distance(shown.at(static_cast<float>(x), static_cast<float>(y)), hex(0xFFFFFF)) < 30)
        ++white;
  EXPECT_GT(white, 500);  // large white letters
  // Nothing of it near the corners.
  EXPECT_EQ(differing(shown, kW - 100, kH - 60, kW - 10, kH - 10, palette::kBackground), 0);
}

TEST_F(RenderHud, ZoneNamesAreWritten) {
  frame_.hud.visible = false;
  const Image without = render(ctx_, renderer_, frame_);
  plan_.zones = {{"capture: west pen", 10, 5, 20, 12}};
  const Image with = render(ctx_, renderer_, frame_);
  // Text just inside the zone's top-left corner, in the capture colour.
  const Pixel corner = world_to_pixel(frame_.view, 10, 12);
  int text = 0;
  for (int y = 4; y < 16; ++y)
    for (int x = 4; x < 110; ++x)
      if (distance(with.at(corner.x + static_cast<float>(x), corner.y + static_cast<float>(y)),
                   hex(palette::kZoneCapture)) < 40)
        ++text;
  EXPECT_GT(text, 40);
  EXPECT_EQ(differing(without, static_cast<int>(corner.x) + 4, static_cast<int>(corner.y) + 4,
                      static_cast<int>(corner.x) + 110, static_cast<int>(corner.y) + 16,
                      palette::kFloor, 8),
            0);
}

}  // namespace
}  // namespace throng::render::test
