#pragma once
// What the headless and window loops share: one live frame put together (sample, camera,
// viewport and input out, HUD), the outputs written at the end of a run, render errors
// turned into exit codes, and the run's closing log line.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "camera_control.hpp"
#include "errors.hpp"
#include "live_view.hpp"
#include "throng/render/frame.hpp"
#include "throng/render/window.hpp"

namespace throng::client_app {

struct FrameToggles {
  bool hud = true;
  bool trails = false;
};

// Samples `live`, moves the camera, sends the viewport (and a player's stick) and returns the
// frame to draw. The frame points into `live` (agents, plan) until its next update.
render::Frame live_frame(LiveView& live, CameraControl& camera, const FrameToggles& toggles,
                         double now_s, float dt_s, float move_x = 0, float move_y = 0);

// Runs `make` (a GL context, the renderer) and turns its RenderError into AppError(Render).
template <class F>
auto or_render_error(const char* what, F&& make) {
  try {
    return make();
  } catch (const render::RenderError& e) {
    throw AppError(ExitCode::Render, std::string(what) + ": " + e.what());
  }
}

// The window the options ask for (size, full screen, MSAA), titled "Throng — <what>";
// RenderError becomes AppError(Render).
std::unique_ptr<render::Window> open_window(const Options& o, const std::string& what);

// The PNG (rgb: top row first) and the snapshot file; RenderError becomes AppError(Output).
void write_png_output(const std::string& path, int width, int height,
                      const std::vector<uint8_t>& rgb);
void write_snapshot_output(const std::string& path, const render::SnapshotFile& snapshot);

// "throng-client: 300 frames in 10.0 s (30.0 fps), ..." at info level: what the run did and
// how the connection went (tests and deploy/demo.sh read it).
void log_run_summary(const LiveView& live, size_t frames, double seconds,
                     const std::string& extra = {});

}  // namespace throng::client_app
