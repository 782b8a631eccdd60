// GLFW window. Input arrives through callbacks (keys, wheel, buttons) that accumulate into the
// window's pending WindowInput; poll() adds the held keys, the drag and the gamepad, then
// hands it over and starts a new one.

#include "throng/render/window.hpp"

#include "gl.hpp"  // before GLFW, which then includes no GL header of its own
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "throng/render/frame.hpp"

namespace throng::render {
namespace {

// GLFW is initialised with the first window and kept for the process: glfwTerminate unloads
// the GL driver (Mesa's allocations would then be reported by LeakSanitizer from an unknown
// module, which tests/lsan.supp cannot name), and a later window would pay its start again.
std::mutex glfw_mutex;
bool glfw_ready = false;
std::string glfw_last_error;

void on_error(int code, const char* description) {
  glfw_last_error = std::to_string(code) + " " + (description != nullptr ? description : "");
}

float stick(float v) {
  constexpr float kDeadZone = 0.18f;  // resting sticks drift
  if (std::fabs(v) < kDeadZone) return 0;
  return std::copysign((std::fabs(v) - kDeadZone) / (1 - kDeadZone), v);
}

// What the callbacks touch (Window::Impl is private to Window).
struct InputState {
  GLFWwindow* window = nullptr;
  WindowInput pending;
  double last_x = 0, last_y = 0;
  bool dragging = false;
};

}  // namespace

struct Window::Impl : InputState {
  bool fullscreen = false;
  int windowed_x = 100, windowed_y = 100, windowed_w = 1280, windowed_h = 720;
  bool gamepad_buttons[GLFW_GAMEPAD_BUTTON_LAST + 1] = {};

  // Framebuffer pixels per screen coordinate (2 on a HiDPI screen).
  void scale(float& sx, float& sy) const {
    int ww = 0, wh = 0, fw = 0, fh = 0;
    glfwGetWindowSize(window, &ww, &wh);
    glfwGetFramebufferSize(window, &fw, &fh);
    sx = ww > 0 ? static_cast<float>(fw) / static_cast<float>(ww) : 1.0f;
    sy = wh > 0 ? static_cast<float>(fh) / static_cast<float>(wh) : 1.0f;
  }
};

namespace {

InputState& impl_of(GLFWwindow* w) {
  return *static_cast<InputState*>(glfwGetWindowUserPointer(w));
}

void on_key(GLFWwindow* w, int key, int /*scancode*/, int action, int /*mods*/) {
  if (action != GLFW_PRESS) return;
  WindowInput& in = impl_of(w).pending;
  switch (key) {
    case GLFW_KEY_ESCAPE:
      in.quit = true;
      break;
    case GLFW_KEY_H:
      in.toggle_hud = true;
      break;
    case GLFW_KEY_T:
      in.toggle_trails = true;
      break;
    case GLFW_KEY_F:
    case GLFW_KEY_F11:
      in.toggle_fullscreen = true;
      break;
    case GLFW_KEY_L:
      in.toggle_follow = true;
      break;
    case GLFW_KEY_HOME:
    case GLFW_KEY_0:
    case GLFW_KEY_KP_0:
      in.fit = true;
      break;
    default:
      break;
  }
}

void on_scroll(GLFWwindow* w, double /*dx*/, double dy) {
  impl_of(w).pending.scroll += static_cast<float>(dy);
}

void on_button(GLFWwindow* w, int button, int action, int /*mods*/) {
  if (button != GLFW_MOUSE_BUTTON_LEFT) return;
  InputState& impl = impl_of(w);
  impl.dragging = action == GLFW_PRESS;
  glfwGetCursorPos(w, &impl.last_x, &impl.last_y);
}

}  // namespace

Window::Window(const WindowOptions& options) : impl_(std::make_unique<Impl>()) {
  {
    std::lock_guard lock(glfw_mutex);
    if (!glfw_ready) {
      glfwSetErrorCallback(on_error);
      if (glfwInit() != GLFW_TRUE)
        throw RenderError("window: cannot initialise GLFW (no display?): " + glfw_last_error);
      glfw_ready = true;
    }
  }
  auto fail = [](const std::string& what) {
    throw RenderError("window: " + what + ": " + glfw_last_error);
  };
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SAMPLES, std::clamp(options.msaa_samples, 0, 16));
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  impl_->windowed_w = std::clamp(options.width, 64, 16384);
  impl_->windowed_h = std::clamp(options.height, 64, 16384);
  impl_->window = glfwCreateWindow(impl_->windowed_w, impl_->windowed_h, options.title.c_str(),
                                   nullptr, nullptr);
  if (impl_->window == nullptr) fail("cannot create a window with OpenGL 3.3 core");
  glfwSetWindowUserPointer(impl_->window, static_cast<InputState*>(impl_.get()));
  glfwMakeContextCurrent(impl_->window);
  glfwSwapInterval(options.vsync ? 1 : 0);
  glfwSetKeyCallback(impl_->window, on_key);
  glfwSetScrollCallback(impl_->window, on_scroll);
  glfwSetMouseButtonCallback(impl_->window, on_button);
  if (options.fullscreen) set_fullscreen(true);
}

Window::~Window() {
  glfwDestroyWindow(impl_->window);
}

WindowInput Window::poll() {
  glfwPollEvents();
  Impl& impl = *impl_;
  GLFWwindow* w = impl.window;
  WindowInput in = impl.pending;
  impl.pending = {};
  if (glfwWindowShouldClose(w)) in.quit = true;

  auto held = [w](int a, int b) {
    return glfwGetKey(w, a) == GLFW_PRESS || glfwGetKey(w, b) == GLFW_PRESS;
  };
  in.move_x = static_cast<float>(held(GLFW_KEY_D, GLFW_KEY_RIGHT)) -
              static_cast<float>(held(GLFW_KEY_A, GLFW_KEY_LEFT));
  in.move_y = static_cast<float>(held(GLFW_KEY_W, GLFW_KEY_UP)) -
              static_cast<float>(held(GLFW_KEY_S, GLFW_KEY_DOWN));

  float sx = 1, sy = 1;
  impl.scale(sx, sy);
  double cx = 0, cy = 0;
  glfwGetCursorPos(w, &cx, &cy);
  in.cursor_x_px = static_cast<float>(cx) * sx;
  in.cursor_y_px = static_cast<float>(cy) * sy;
  if (impl.dragging) {
    in.drag_dx_px = static_cast<float>(cx - impl.last_x) * sx;
    in.drag_dy_px = static_cast<float>(cy - impl.last_y) * sy;
  }
  impl.last_x = cx;
  impl.last_y = cy;

  // The first gamepad: the left stick steers (its y axis points down), buttons toggle.
  for (int jid = GLFW_JOYSTICK_1; jid <= GLFW_JOYSTICK_LAST; ++jid) {
    GLFWgamepadstate pad;
    if (glfwJoystickIsGamepad(jid) != GLFW_TRUE || glfwGetGamepadState(jid, &pad) != GLFW_TRUE)
      continue;
    const float gx = stick(pad.axes[GLFW_GAMEPAD_AXIS_LEFT_X]);
    const float gy = -stick(pad.axes[GLFW_GAMEPAD_AXIS_LEFT_Y]);
    if (gx != 0 || gy != 0) {
      in.move_x = gx;
      in.move_y = gy;
    }
    auto pressed = [&](int b) {
      const bool down = pad.buttons[b] == GLFW_PRESS;
      const bool edge = down && !impl.gamepad_buttons[b];
      impl.gamepad_buttons[b] = down;
      return edge;
    };
    if (pressed(GLFW_GAMEPAD_BUTTON_Y)) in.toggle_follow = true;
    if (pressed(GLFW_GAMEPAD_BUTTON_BACK)) in.fit = true;
    if (pressed(GLFW_GAMEPAD_BUTTON_START)) in.toggle_hud = true;
    break;
  }
  in.move_x = std::clamp(in.move_x, -1.0f, 1.0f);
  in.move_y = std::clamp(in.move_y, -1.0f, 1.0f);
  return in;
}

void Window::swap() {
  glfwSwapBuffers(impl_->window);
}

void Window::set_fullscreen(bool on) {
  Impl& impl = *impl_;
  if (on == impl.fullscreen) return;
  if (on) {
    GLFWmonitor* monitor = glfwGetPrimaryMonitor();
    const GLFWvidmode* mode = monitor != nullptr ? glfwGetVideoMode(monitor) : nullptr;
    if (mode == nullptr) return;  // no monitor to fill (Xvfb without RandR): stay windowed
    glfwGetWindowPos(impl.window, &impl.windowed_x, &impl.windowed_y);
    glfwGetWindowSize(impl.window, &impl.windowed_w, &impl.windowed_h);
    glfwSetWindowMonitor(impl.window, monitor, 0, 0, mode->width, mode->height, mode->refreshRate);
  } else {
    glfwSetWindowMonitor(impl.window, nullptr, impl.windowed_x, impl.windowed_y, impl.windowed_w,
                         impl.windowed_h, 0);
  }
  impl.fullscreen = on;
}

bool Window::fullscreen() const {
  return impl_->fullscreen;
}

int Window::framebuffer_width() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return w;
}

int Window::framebuffer_height() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return h;
}

void Window::bind_default_framebuffer() {
  if (glfwGetCurrentContext() != impl_->window) glfwMakeContextCurrent(impl_->window);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace throng::render
