// The GLFW window, where a display exists (skipped otherwise; `xvfb-run` gives one).

#include <gtest/gtest.h>

#include <cstdlib>

#include "render/render_support.hpp"
#include "throng/render/window.hpp"

namespace throng::render::test {
namespace {

bool have_display() {
  const char* x = std::getenv("DISPLAY");
  const char* wl = std::getenv("WAYLAND_DISPLAY");
  return (x != nullptr && *x != '\0') || (wl != nullptr && *wl != '\0');
}

TEST(RenderWindow, OpensDrawsAndPolls) {
  if (!have_display()) GTEST_SKIP() << "no display (DISPLAY unset): run under xvfb-run to test";
  WindowOptions options;
  options.width = 320;
  options.height = 240;
  options.vsync = false;
  options.title = "throng render test";
  Window window(options);
  EXPECT_GT(window.framebuffer_width(), 0);
  EXPECT_GT(window.framebuffer_height(), 0);
  const FloorPlan plan = test_plan();
  Renderer renderer;
  const std::vector<AgentInstance> agents = {agent(1, 20, 15, AgentKind::Tracked)};
  for (int i = 0; i < 3; ++i) {
    const WindowInput in = window.poll();
    EXPECT_FALSE(in.quit);
    EXPECT_FLOAT_EQ(in.move_x, 0.0f);  // nobody at the keyboard
    window.bind_default_framebuffer();
    Frame frame;
    frame.plan = &plan;
    frame.agents = agents;
    frame.view = fit_view(plan, window.framebuffer_width(), window.framebuffer_height());
    renderer.draw(frame);
    window.swap();
  }
  // Full screen and back (a display without monitors keeps the window as it is).
  window.set_fullscreen(true);
  window.poll();
  window.set_fullscreen(false);
  EXPECT_FALSE(window.fullscreen());
}

TEST(RenderWindow, NoDisplayIsARenderError) {
  if (have_display()) GTEST_SKIP() << "a display is present";
  EXPECT_THROW(Window(WindowOptions{}), RenderError);
}

}  // namespace
}  // namespace throng::render::test
