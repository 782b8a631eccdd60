#pragma once
// A GLFW window with a GL 3.3 core context: vsync, resizable, full screen for installations,
// keyboard, mouse and gamepad input gathered into WindowInput once per frame.

#include <memory>
#include <string>

namespace throng::render {

struct WindowOptions {
  int width = 1280, height = 720;  // window size (screen coordinates), ignored in full screen
  bool fullscreen = false;         // on the primary monitor at its current video mode
  bool vsync = true;
  int msaa_samples = 4;
  std::string title = "Throng";
};

// What happened since the last poll.
struct WindowInput {
  float move_x = 0, move_y = 0;  // WASD/arrows or gamepad left stick, -1..1, +y = north (up)
  float drag_dx_px = 0, drag_dy_px = 0;    // mouse drag (left button) in framebuffer pixels
  float scroll = 0;                        // wheel steps, + = away from the user (zoom in)
  float cursor_x_px = 0, cursor_y_px = 0;  // cursor (framebuffer pixels, top-left origin)
  bool quit = false;                       // Esc / window closed
  bool toggle_hud = false, toggle_trails = false, toggle_fullscreen = false;  // H, T, F11/F
  bool toggle_follow = false, fit = false;  // L (follow own/first leader), Home/0 (fit)
};

// One window per process at a time is the intended use (GLFW is initialised with the first
// window and kept until the process ends). Its context is current on the creating thread.
class Window {
public:
  explicit Window(const WindowOptions& options);  // throws RenderError (no display...)
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  WindowInput poll();  // glfwPollEvents, keyboard, mouse, gamepad
  void swap();
  void set_fullscreen(bool on);
  [[nodiscard]] bool fullscreen() const;
  [[nodiscard]] int framebuffer_width() const;
  [[nodiscard]] int framebuffer_height() const;
  void bind_default_framebuffer();  // glBindFramebuffer(0) and the context current

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace throng::render
