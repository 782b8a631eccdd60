// Live run in a GLFW window: vsync paces the frames; the mouse pans (drag) and zooms (wheel),
// keys toggle the HUD (H), trails (T), full screen (F/F11), following (L) and fit (Home/0);
// players steer with WASD/arrows or a gamepad's left stick. Until closed, Esc, or --seconds.

#include <algorithm>
#include <chrono>
#include <thread>

#include <spdlog/spdlog.h>

#include "client_loop.hpp"
#include "loop_common.hpp"
#include "throng/render/renderer.hpp"
#include "throng/render/window.hpp"

namespace throng::client_app {

namespace {
// Vsync paces a window on a real display; where it does not (Xvfb, some drivers) frames are
// spaced at least this far apart so that the client does not take a whole core for frames
// nobody can see.
constexpr double kMaxWindowFps = 60.0;
}  // namespace

void run_window(const Options& o) {
  using Clock = std::chrono::steady_clock;
  auto window = open_window(o, o.server);
  auto renderer = or_render_error("renderer", [] { return std::make_unique<render::Renderer>(); });
  LiveView live(o);
  CameraControl camera(window->framebuffer_width(), window->framebuffer_height());
  camera.set_follow(o.follow);
  FrameToggles toggles{o.hud, o.trails};
  size_t frames = 0;
  const auto start = Clock::now();
  double last_s = 0;
  auto next_frame = start;
  const auto min_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / kMaxWindowFps));
  for (;;) {
    std::this_thread::sleep_until(next_frame);
    next_frame = std::max(next_frame + min_period, Clock::now());
    const auto in = window->poll();
    if (in.quit || stop_requested()) break;
    if (in.toggle_hud) toggles.hud = !toggles.hud;
    if (in.toggle_trails) toggles.trails = !toggles.trails;
    if (in.toggle_fullscreen) window->set_fullscreen(!window->fullscreen());
    if (in.toggle_follow) camera.set_follow(!camera.following());
    if (in.fit) camera.fit();
    camera.resize(window->framebuffer_width(), window->framebuffer_height());
    camera.pan(in.drag_dx_px, in.drag_dy_px);
    camera.zoom(in.scroll, in.cursor_x_px, in.cursor_y_px);
    const double t = std::chrono::duration<double>(Clock::now() - start).count();
    const auto frame =
        live_frame(live, camera, toggles, t, static_cast<float>(t - last_s), in.move_x, in.move_y);
    last_s = t;
    window->bind_default_framebuffer();
    renderer->draw(frame);
    camera.set_left_inset(renderer->hud_right_px());
    window->swap();
    ++frames;
    if (live.refused()) {
      throw AppError(ExitCode::Refused, "the server refused this client: " + live.reason());
    }
    if (o.seconds > 0 && t >= o.seconds) break;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (!o.save_snapshot.empty()) write_snapshot_output(o.save_snapshot, live.snapshot_file());
  log_run_summary(live, frames, seconds);
}

}  // namespace throng::client_app
