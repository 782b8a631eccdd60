#include "loop_common.hpp"

#include <spdlog/spdlog.h>

#include "throng/render/image.hpp"
#include "throng/render/snapshot_file.hpp"

namespace throng::client_app {

render::Frame live_frame(LiveView& live, CameraControl& camera, const FrameToggles& toggles,
                         double now_s, float dt_s, float move_x, float move_y) {
  live.update(camera.following());
  camera.update(live.plan(), live.followed(), dt_s);
  live.send(render::visible_rect(camera.view()), move_x, move_y);
  render::Frame f;
  f.plan = live.plan();
  f.agents = live.agents();
  f.view = camera.view();
  live.fill_hud(f.hud, now_s);
  f.hud.visible = toggles.hud;
  f.trails = toggles.trails;
  f.time_s = now_s;
  return f;
}

void write_png_output(const std::string& path, int width, int height,
                      const std::vector<uint8_t>& rgb) {
  try {
    render::write_png(path, width, height, rgb);
  } catch (const render::RenderError& e) {
    throw AppError(ExitCode::Output, std::string("--png: ") + e.what());
  }
  spdlog::info("wrote {} ({}x{})", path, width, height);
}

void write_snapshot_output(const std::string& path, const render::SnapshotFile& snapshot) {
  try {
    render::write_snapshot_file(path, snapshot);
  } catch (const render::RenderError& e) {
    throw AppError(ExitCode::Output, std::string("--save-snapshot: ") + e.what());
  }
  spdlog::info("wrote {} (tick {}, {} agents)", path, snapshot.tick, snapshot.agents.size());
}

void log_run_summary(const LiveView& live, size_t frames, double seconds,
                     const std::string& extra) {
  const auto s = live.stats();
  spdlog::info(
      "throng-client: {} frames in {:.1f} s ({:.1f} fps){}; connects {}, reconnects {}, "
      "snapshots {}, state changes {}, {} agents in the last frame",
      frames, seconds, seconds > 0 ? static_cast<double>(frames) / seconds : 0.0, extra, s.connects,
      s.reconnects, s.snapshots, live.state_changes(), live.agents().size());
}

std::unique_ptr<render::Window> open_window(const Options& o, const std::string& what) {
  render::WindowOptions wo;
  wo.width = o.width;
  wo.height = o.height;
  wo.fullscreen = o.fullscreen;
  wo.msaa_samples = o.msaa;
  wo.title = "Throng \u2014 " + what;
  return or_render_error("window", [&] { return std::make_unique<render::Window>(wo); });
}

}  // namespace throng::client_app
