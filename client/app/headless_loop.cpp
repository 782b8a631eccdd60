// Headless live run: EGL offscreen, one frame per slot of the FramePacer at --fps for
// --seconds, each frame (repeated when rendering fell behind) into the video; the last frame
// into the PNG and the snapshot file.

#include <chrono>
#include <csignal>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>

#include "client_loop.hpp"
#include "frame_pacer.hpp"
#include "loop_common.hpp"
#include "throng/render/headless.hpp"
#include "throng/render/renderer.hpp"
#include "video_recorder.hpp"

namespace throng::client_app {

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}
}  // namespace

void install_stop_signals() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}
bool stop_requested() {
  return g_stop != 0;
}

void run_headless(const Options& o) {
  using Clock = std::chrono::steady_clock;
  auto context = or_render_error("headless context", [&] {
    return std::make_unique<render::HeadlessContext>(o.width, o.height, o.msaa);
  });
  spdlog::info("headless: {}x{} on {}", o.width, o.height, context->gl_renderer());
  auto renderer = or_render_error("renderer", [] { return std::make_unique<render::Renderer>(); });
  // The video file is opened before connecting: a bad path fails at once, not after the run.
  std::optional<VideoRecorder> video;
  if (!o.video.empty()) {
    video.emplace(o.video, o.width, o.height, o.fps);
    spdlog::info("video: {} ({}, {} fps)", o.video, video->codec(), o.fps);
  }
  LiveView live(o);
  CameraControl camera(o.width, o.height);
  camera.set_follow(o.follow);
  const FrameToggles toggles{o.hud, o.trails};
  FramePacer pacer(o.fps, o.seconds);
  std::vector<uint8_t> rgb;
  size_t rendered = 0;
  const auto start = Clock::now();
  double last_s = 0;
  while (!pacer.done() && !stop_requested()) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(pacer.next_slot_s())));
    const double t = std::chrono::duration<double>(Clock::now() - start).count();
    const auto frame = live_frame(live, camera, toggles, t, static_cast<float>(t - last_s));
    last_s = t;
    context->bind();
    renderer->draw(frame);
    ++rendered;
    const size_t copies = pacer.fill(t);
    if (video) {
      context->read_rgb(rgb);
      video->write(rgb, copies);
    }
    if (live.refused()) {
      throw AppError(ExitCode::Refused, "the server refused this client: " + live.reason());
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::string extra;
  if (video) {
    // Slots not reached (stopped early) stay unwritten: the video is as long as the run was.
    video->close();
    extra = ", video " + std::to_string(video->frames()) + " frames (" + video->codec() + ")";
    spdlog::info("wrote {} ({} frames at {} fps)", o.video, video->frames(), o.fps);
  }
  if (!o.png.empty()) {
    context->read_rgb(rgb);
    write_png_output(o.png, context->width(), context->height(), rgb);
  }
  if (!o.save_snapshot.empty()) write_snapshot_output(o.save_snapshot, live.snapshot_file());
  log_run_summary(live, rendered, seconds, extra);
}

}  // namespace throng::client_app
