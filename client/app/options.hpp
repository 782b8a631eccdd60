#pragma once
// throng-client's command line (docs/client.md). Scripts rely on two forms (keep them stable):
//   throng-client --server HOST:PORT --headless --seconds S --png FILE [--video FILE]
//   throng-client --snapshot FILE --headless --png OUT

#include <cstdint>
#include <string>

namespace CLI {
class App;
}

namespace throng::client_app {

enum class Role : uint8_t { Spectator, Player };
enum class Display : uint8_t { Headless, Window };

struct Options {
  std::string server = "127.0.0.1:7777";  // HOST:PORT ([v6]:PORT for IPv6 literals)
  std::string snapshot;                   // render this saved snapshot instead (no network)
  Display display = Display::Window;      // --headless for EGL offscreen
  bool fullscreen = false;
  Role role = Role::Spectator;
  std::string name = "throng-client";
  int width = 1280, height = 720;  // framebuffer pixels (window: initial size)
  double fps = 30;                 // headless frame rate and the video's rate
  double seconds = 0;              // run length; 0: headless 10 s, window until closed
  std::string png;                 // the last frame as PNG
  // Headless live runs: the last frame drawn again at this size for the PNG (0: the
  // framebuffer's), so a small, cheap video can come with a large still.
  int png_width = 0, png_height = 0;
  std::string video;          // every frame as .mp4 (headless)
  std::string save_snapshot;  // the last frame as a snapshot file
  bool trails = false;
  bool hud = true;
  bool follow = false;  // the camera follows the own leader (players) or a tracked leader
  int msaa = 4;
  std::string log_level = "info";
  // Derived from `server`.
  std::string host;
  uint16_t port = 0;

  [[nodiscard]] bool from_snapshot() const { return !snapshot.empty(); }
};

inline constexpr double kDefaultHeadlessSeconds = 10.0;

// Declares every option on `app`, writing into `o`.
void add_options(CLI::App& app, Options& o);
// Checks what CLI11 cannot check option by option and fills the derived fields; throws
// AppError(BadOptions) naming the problem.
void finish_options(Options& o);

}  // namespace throng::client_app
