// --snapshot FILE: a saved frame rendered with no network, fitted to its floor plan; headless
// into --png (tests compare pixels), or in a window until it is closed.

#include <spdlog/spdlog.h>

#include "camera_control.hpp"
#include "client_loop.hpp"
#include "loop_common.hpp"
#include "throng/render/headless.hpp"
#include "throng/render/renderer.hpp"
#include "throng/render/snapshot_file.hpp"
#include "throng/render/window.hpp"
#include "world_frame.hpp"

namespace throng::client_app {

namespace {

render::Frame snapshot_frame(const render::SnapshotFile& s, const std::string& path,
                             const render::View2D& view, bool hud, bool trails) {
  render::Frame f;
  f.plan = &s.plan;
  f.agents = s.agents;
  f.view = view;
  f.hud.visible = hud;
  f.hud.mode = s.mode;
  f.hud.status = "snapshot " + path + ", tick " + std::to_string(s.tick);
  count_kinds(s.agents, f.hud);
  f.trails = trails;
  return f;
}

}  // namespace

void render_snapshot(const Options& o) {
  render::SnapshotFile snapshot;
  try {
    snapshot = render::read_snapshot_file(o.snapshot);
  } catch (const render::RenderError& e) {
    throw AppError(ExitCode::BadSnapshot, std::string("--snapshot: ") + e.what());
  }
  spdlog::info("snapshot {}: scene '{}', tick {}, {} agents", o.snapshot, snapshot.plan.name,
               snapshot.tick, snapshot.agents.size());
  if (o.display == Display::Headless) {
    auto context = or_render_error("headless context", [&] {
      return std::make_unique<render::HeadlessContext>(o.width, o.height, o.msaa);
    });
    auto renderer =
        or_render_error("renderer", [] { return std::make_unique<render::Renderer>(); });
    CameraControl camera(o.width, o.height);
    camera.update(&snapshot.plan, nullptr, 0);
    context->bind();
    renderer->draw(snapshot_frame(snapshot, o.snapshot, camera.view(), o.hud, o.trails));
    // Once the HUD panel's width is known, again with the floor clear of it where there is room.
    camera.set_left_inset(renderer->hud_right_px());
    if (camera.left_inset() > 0) {
      camera.update(&snapshot.plan, nullptr, 0);
      renderer->draw(snapshot_frame(snapshot, o.snapshot, camera.view(), o.hud, o.trails));
    }
    std::vector<uint8_t> rgb;
    context->read_rgb(rgb);
    write_png_output(o.png, context->width(), context->height(), rgb);
  } else {
    auto window = open_window(o, o.snapshot);
    auto renderer =
        or_render_error("renderer", [] { return std::make_unique<render::Renderer>(); });
    CameraControl camera(window->framebuffer_width(), window->framebuffer_height());
    bool hud = o.hud;
    for (;;) {
      const auto in = window->poll();
      if (in.quit || stop_requested()) break;
      if (in.toggle_hud) hud = !hud;
      if (in.toggle_fullscreen) window->set_fullscreen(!window->fullscreen());
      if (in.fit) camera.fit();
      camera.resize(window->framebuffer_width(), window->framebuffer_height());
      camera.pan(in.drag_dx_px, in.drag_dy_px);
      camera.zoom(in.scroll, in.cursor_x_px, in.cursor_y_px);
      camera.update(&snapshot.plan, nullptr, 0);
      window->bind_default_framebuffer();
      renderer->draw(snapshot_frame(snapshot, o.snapshot, camera.view(), hud, false));
      camera.set_left_inset(renderer->hud_right_px());
      window->swap();
    }
  }
  if (!o.save_snapshot.empty()) write_snapshot_output(o.save_snapshot, snapshot);
}

}  // namespace throng::client_app
