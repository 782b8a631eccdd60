// Headless live run: EGL offscreen, one frame per slot of the FramePacer at --fps for
// --seconds, each frame (repeated when rendering fell behind) into the video; the last frame
// into the PNG and the snapshot file.

#include <algorithm>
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
  // Where a frame's time goes (ms, summed): the demo picks sizes and rates from these.
  double draw_ms = 0, encode_ms = 0;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  const auto start = Clock::now();
  double last_s = 0;
  while (!pacer.done() && !stop_requested()) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(pacer.next_slot_s())));
    const double t = std::chrono::duration<double>(Clock::now() - start).count();
    const auto frame = live_frame(live, camera, toggles, t, static_cast<float>(t - last_s));
    last_s = t;
    auto phase = Clock::now();
    context->bind();
    renderer->draw(frame);
    camera.set_left_inset(renderer->hud_right_px());
    ++rendered;
    const size_t copies = pacer.fill(t);
    if (video) {
      context->read_rgb(rgb);  // waits for the GPU (llvmpipe: the drawing itself)
      draw_ms += ms_since(phase);
      phase = Clock::now();
      video->write(rgb, copies);
      encode_ms += ms_since(phase);
    } else {
      draw_ms += ms_since(phase);
    }
    if (live.refused()) {
      throw AppError(ExitCode::Refused, "the server refused this client: " + live.reason());
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::string extra;
  const double n = static_cast<double>(std::max<size_t>(1, rendered));
  extra = fmt::format(", draw {:.1f} ms/frame", draw_ms / n);
  // The PNG before the video's flush (which takes a while), so that a frame drawn again at
  // the PNG's size follows the run's last one at once.
  if (!o.png.empty()) {
    if (o.png_width != o.width || o.png_height != o.height) {
      // The last moment drawn once more at the PNG's size (the camera refits or keeps its
      // target at the new size; one frame's difference from the video's last frame).
      context->resize(o.png_width, o.png_height);
      camera.resize(o.png_width, o.png_height);
      const double t = std::chrono::duration<double>(Clock::now() - start).count();
      const auto frame = live_frame(live, camera, toggles, t, static_cast<float>(t - last_s));
      context->bind();
      renderer->draw(frame);
    }
    context->read_rgb(rgb);
    write_png_output(o.png, context->width(), context->height(), rgb);
  }
  if (video) {
    // Slots not reached (stopped early) stay unwritten: the video is as long as the run was.
    const auto phase = Clock::now();
    video->close();
    encode_ms += ms_since(phase);
    extra += fmt::format(", encode {:.1f} ms/frame, video {} frames ({})", encode_ms / n,
                         video->frames(), video->codec());
    spdlog::info("wrote {} ({} frames at {} fps)", o.video, video->frames(), o.fps);
  }
  if (!o.save_snapshot.empty()) write_snapshot_output(o.save_snapshot, live.snapshot_file());
  log_run_summary(live, rendered, seconds, extra);
}

}  // namespace throng::client_app
