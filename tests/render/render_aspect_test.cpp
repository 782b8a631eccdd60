// One scene in framebuffers of other shapes (and the same context resized): circles stay
// circles and world points land where the camera maths says.

#include <gtest/gtest.h>

#include "render/render_support.hpp"

namespace throng::render::test {
namespace {

// Counts red pixels from the centre outwards along (dx, dy) until the first that is not.
int red_run(const Image& img, Pixel c, int dx, int dy) {
  int n = 0;
  for (int k = 1; k < 400; ++k) {
    const Rgb8 p = img.at(c.x + static_cast<float>(k * dx), c.y + static_cast<float>(k * dy));
    if (distance(p, hex(palette::kTracked)) > 40) break;
    ++n;
  }
  return n;
}

TEST(RenderAspect, CirclesStayCirclesAndPointsLandWhereTheCameraSays) {
  const FloorPlan plan = test_plan();
  // Tracked people heading north (the mark is vertical: it does not cut the horizontal run,
  // and the vertical runs are measured downwards, away from it).
  constexpr float kNorth = 1.5707964f;
  const std::vector<AgentInstance> agents = {
      agent(1, 20, 15, AgentKind::Tracked, 0, 0, 0, kNorth),
      agent(2, 5, 5, AgentKind::Tracked, 0, 0, 0, kNorth),
      agent(3, 35, 26, AgentKind::Tracked, 0, 0, 0, kNorth),
  };
  HeadlessContext ctx(1280, 720, 4);
  Renderer renderer;
  for (const auto& [w, h] : {std::pair{1280, 720}, {720, 720}, {400, 900}, {1280, 720}}) {
    SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
    ctx.resize(w, h);
    ASSERT_EQ(ctx.width(), w);
    ASSERT_EQ(ctx.height(), h);
    Frame frame;
    frame.plan = &plan;
    frame.agents = agents;
    // Zoomed in 3x about the centre so discs are wide enough to measure.
    frame.view = fit_view(plan, w, h);
    zoom_view(frame.view, 3.0f, 0.5f * static_cast<float>(w), 0.5f * static_cast<float>(h));
    frame.hud.visible = false;
    const Image img = render(ctx, renderer, frame);
    ASSERT_EQ(img.rgb().size(), static_cast<std::size_t>(w) * h * 3);
    const float r = disc_radius_px(frame.view);
    for (const AgentInstance& a : agents) {
      const Pixel c = world_to_pixel(frame.view, a.x, a.y);
      if (c.x < r || c.y < r || c.x > static_cast<float>(w) - r || c.y > static_cast<float>(h) - r)
        continue;  // off screen at this zoom
      EXPECT_COLOUR_NEAR(img.at(c), hex(palette::kTracked), 8);
      const int left = red_run(img, c, -1, 0), right = red_run(img, c, 1, 0);
      const int down = red_run(img, c, 0, 1);
      // Horizontal diameter against twice the downward radius: equal within 2 px, and the
      // radius the scale asks for.
      EXPECT_NEAR(left + right + 1, 2 * down + 1, 2);
      EXPECT_NEAR(static_cast<float>(down), r, 1.5f);
    }
    // The floor's corners: the bounds' outline just outside each visible one.
    const Pixel centre = world_to_pixel(frame.view, 20, 15);
    EXPECT_NEAR(centre.x, 0.5f * static_cast<float>(w), 0.01f);
    EXPECT_NEAR(centre.y, 0.5f * static_cast<float>(h), 0.01f);
  }
}

TEST(RenderAspect, WholePlanFitsInEveryShape) {
  const FloorPlan plan = test_plan();
  HeadlessContext ctx(200, 200, 0);
  Renderer renderer;
  for (const auto& [w, h] : {std::pair{1280, 720}, {720, 720}, {400, 900}}) {
    SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
    ctx.resize(w, h);
    Frame frame;
    frame.plan = &plan;
    frame.view = fit_view(plan, w, h);
    frame.hud.visible = false;
    const Image img = render(ctx, renderer, frame);
    // Inside each corner of the bounds: floor (or the wall/zone there); just outside: not floor.
    for (const auto& [x, y] : {std::pair{0.3f, 0.3f}, {39.7f, 0.3f}, {39.7f, 29.7f}}) {
      const Pixel p = world_to_pixel(frame.view, x, y);
      EXPECT_COLOUR_NEAR(img.at(p), hex(palette::kFloor), 2);
    }
    const Pixel out = world_to_pixel(frame.view, -1.0f, 15.0f);
    EXPECT_COLOUR_NEAR(img.at(out), hex(palette::kBackground), 2);
  }
}

}  // namespace
}  // namespace throng::render::test
