#include "options.hpp"

#include <CLI/CLI.hpp>

#include "errors.hpp"
#include "throng/client/address.hpp"

namespace throng::client_app {

void add_options(CLI::App& app, Options& o) {
  app.add_option("--server", o.server, "Server address HOST:PORT")->capture_default_str();
  app.add_option("--snapshot", o.snapshot, "Render this saved snapshot file (no network)");
  auto* headless = app.add_flag_callback(
      "--headless", [&o] { o.display = Display::Headless; },
      "Render offscreen (EGL, no display); the default is a window");
  auto* window = app.add_flag_callback(
      "--window", [&o] { o.display = Display::Window; }, "Open a window (GLFW)");
  headless->excludes(window);
  app.add_flag("--fullscreen", o.fullscreen, "Window: start full screen");
  app.add_option_function<std::string>(
         "--role",
         [&o](const std::string& role) {
           o.role = role == "player" ? Role::Player : Role::Spectator;
         },
         "spectator watches, player steers its own leader")
      ->transform(CLI::IsMember({"spectator", "player"}, CLI::ignore_case))
      ->default_str("spectator");
  app.add_option("--name", o.name, "Name the server shows operators")->capture_default_str();
  app.add_option("--width", o.width, "Framebuffer width (px)")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  app.add_option("--height", o.height, "Framebuffer height (px)")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  app.add_option("--fps", o.fps, "Headless frame rate and the video's rate")
      ->check(CLI::Range(1.0, 240.0))
      ->capture_default_str();
  app.add_option("--seconds", o.seconds, "Run length (0: headless 10 s, a window until closed)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--png", o.png, "Write the last frame as PNG");
  app.add_option("--png-width", o.png_width, "Headless: the PNG's width (0: --width)")
      ->check(CLI::Range(0, 8192));
  app.add_option("--png-height", o.png_height, "Headless: the PNG's height (0: --height)")
      ->check(CLI::Range(0, 8192));
  app.add_option("--video", o.video, "Headless: write every frame as .mp4 (H.264, else MPEG-4)");
  app.add_option("--save-snapshot", o.save_snapshot, "Write the last frame as a snapshot file");
  app.add_flag("--trails", o.trails, "Short trails behind tracked people and remote players");
  app.add_flag_callback(
      "--no-hud", [&o] { o.hud = false; }, "Hide the heads-up display");
  app.add_flag("--follow", o.follow, "The camera follows the own leader (else a tracked leader)");
  app.add_option("--msaa", o.msaa, "Multisample anti-aliasing samples (0: off)")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  app.add_option("--log-level", o.log_level, "Log level")
      ->transform(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"},
                                CLI::ignore_case))
      ->capture_default_str();
}

void finish_options(Options& o) {
  auto bad = [](const std::string& why) { throw AppError(ExitCode::BadOptions, why); };
  if (o.display == Display::Window && !o.png.empty()) {
    bad("--png is written by the headless client (--headless)");
  }
  if (o.from_snapshot()) {
    if (!o.video.empty()) bad("--video records a live session; --snapshot renders one frame");
    if (o.display == Display::Headless && o.png.empty()) {
      bad("--snapshot FILE --headless needs --png OUT");
    }
    return;
  }
  if (!client::split_host_port(o.server, o.host, o.port)) {
    bad("--server: expected HOST:PORT (or [IPv6]:PORT), got '" + o.server + "'");
  }
  if (o.display == Display::Window && !o.video.empty()) {
    bad("--video is written by the headless client (--headless)");
  }
  // H.264 (4:2:0) needs even sizes; so does MPEG-4 in an .mp4.
  if (!o.video.empty() && (o.width % 2 != 0 || o.height % 2 != 0)) {
    bad("--video needs an even --width and --height, got " + std::to_string(o.width) + "x" +
        std::to_string(o.height));
  }
  if (o.display == Display::Headless && o.seconds <= 0) o.seconds = kDefaultHeadlessSeconds;
  if ((o.png_width > 0 && o.png_width < 16) || (o.png_height > 0 && o.png_height < 16)) {
    bad("--png-width/--png-height: at least 16 pixels");
  }
  if (o.png_width == 0) o.png_width = o.width;
  if (o.png_height == 0) o.png_height = o.height;
}

}  // namespace throng::client_app
