// EGL on Mesa's surfaceless platform: no display server, no window, no pbuffer; the context
// draws into our own framebuffer objects.
//
//   draw_fbo (multisampled RGBA8 renderbuffer)  --glBlitFramebuffer-->  resolve_fbo (RGBA8)
//                                                                         --glReadPixels--> RGB
//
// Without MSAA the draw target is the resolve framebuffer itself.

#include "throng/render/headless.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>

#include "gl.hpp"
#include "throng/render/frame.hpp"

namespace throng::render {
namespace {

constexpr int kMaxSize = 16384;

std::string egl_error(const char* what) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%04x", eglGetError());
  return std::string("headless GL: ") + what + " failed (EGL error " + buf + ")";
}

// One EGL display per process, initialised by the first context and kept: eglTerminate would
// end every other context on it, and it unloads Mesa's driver, whose allocations LeakSanitizer
// then reports from an unknown module (tests/lsan.supp can only name loaded libraries).
EGLDisplay acquire_display() {
  static std::mutex mutex;
  static EGLDisplay shared = EGL_NO_DISPLAY;
  std::lock_guard lock(mutex);
  if (shared != EGL_NO_DISPLAY) return shared;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_ext == nullptr || std::strstr(client_ext, "EGL_MESA_platform_surfaceless") == nullptr)
    throw RenderError(
        "headless GL: EGL has no surfaceless platform (EGL_MESA_platform_surfaceless)");
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr)
    throw RenderError("headless GL: no eglGetPlatformDisplayEXT");
  EGLDisplay display =
      get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) throw RenderError(egl_error("eglGetPlatformDisplayEXT"));
  if (eglInitialize(display, nullptr, nullptr) != EGL_TRUE)
    throw RenderError(egl_error("eglInitialize"));
  shared = display;
  return shared;
}

void check_size(int width, int height) {
  if (width < 1 || height < 1 || width > kMaxSize || height > kMaxSize)
    throw RenderError("headless GL: framebuffer size " + std::to_string(width) + "x" +
                      std::to_string(height) + " out of range 1..16384");
}

}  // namespace

struct HeadlessContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  int width = 0, height = 0, samples = 0;
  GLuint draw_fbo = 0, draw_rb = 0;        // multisampled (samples > 1 only)
  GLuint resolve_fbo = 0, resolve_rb = 0;  // single-sampled, read back

  void make_current() const {
    if (eglGetCurrentContext() != context &&
        eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE)
      throw RenderError(egl_error("eglMakeCurrent"));
  }

  void free_framebuffers() {
    if (draw_fbo != 0) glDeleteFramebuffers(1, &draw_fbo);
    if (draw_rb != 0) glDeleteRenderbuffers(1, &draw_rb);
    if (resolve_fbo != 0) glDeleteFramebuffers(1, &resolve_fbo);
    if (resolve_rb != 0) glDeleteRenderbuffers(1, &resolve_rb);
    draw_fbo = draw_rb = resolve_fbo = resolve_rb = 0;
  }

  static void attach(GLuint& fbo, GLuint& rb, int samples, int w, int h) {
    glGenFramebuffers(1, &fbo);
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    if (samples > 1)
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    else
      glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      char buf[24];
      std::snprintf(buf, sizeof buf, "0x%04x", status);
      throw RenderError(std::string("headless GL: framebuffer incomplete (") + buf + ", " +
                        std::to_string(samples) + " samples)");
    }
  }

  void make_framebuffers(int w, int h) {
    free_framebuffers();
    if (samples > 1) attach(draw_fbo, draw_rb, samples, w, h);
    attach(resolve_fbo, resolve_rb, 0, w, h);
    width = w;
    height = h;
    bind();
    glViewport(0, 0, w, h);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    gl::check("headless GL: framebuffer");
  }

  void bind() const { glBindFramebuffer(GL_FRAMEBUFFER, samples > 1 ? draw_fbo : resolve_fbo); }
};

HeadlessContext::HeadlessContext(int width, int height, int msaa_samples)
    : impl_(std::make_unique<Impl>()) {
  check_size(width, height);
  if (msaa_samples < 0 || msaa_samples > 64)
    throw RenderError("headless GL: msaa_samples " + std::to_string(msaa_samples) +
                      " out of range 0..64");
  impl_->display = acquire_display();
  try {
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) throw RenderError(egl_error("eglBindAPI"));
    const char* ext = eglQueryString(impl_->display, EGL_EXTENSIONS);
    if (ext == nullptr || std::strstr(ext, "EGL_KHR_no_config_context") == nullptr ||
        std::strstr(ext, "EGL_KHR_surfaceless_context") == nullptr)
      throw RenderError("headless GL: EGL lacks EGL_KHR_no_config_context/surfaceless_context");
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                              3,
                              EGL_CONTEXT_MINOR_VERSION,
                              3,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                              EGL_NONE};
    impl_->context = eglCreateContext(impl_->display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (impl_->context == EGL_NO_CONTEXT)
      throw RenderError(egl_error("eglCreateContext (OpenGL 3.3 core)"));
    impl_->make_current();
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    impl_->samples = std::min(msaa_samples, static_cast<int>(max_samples));
    impl_->make_framebuffers(width, height);
  } catch (...) {
    if (impl_->context != EGL_NO_CONTEXT) {
      eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(impl_->display, impl_->context);
    }
    throw;
  }
}

HeadlessContext::~HeadlessContext() {
  if (eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context) == EGL_TRUE)
    impl_->free_framebuffers();
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(impl_->display, impl_->context);
}

void HeadlessContext::resize(int width, int height) {
  check_size(width, height);
  impl_->make_current();
  if (width == impl_->width && height == impl_->height) return;
  impl_->make_framebuffers(width, height);
}

void HeadlessContext::bind() {
  impl_->make_current();
  impl_->bind();
}

int HeadlessContext::width() const {
  return impl_->width;
}
int HeadlessContext::height() const {
  return impl_->height;
}

void HeadlessContext::read_rgb(std::vector<uint8_t>& out) {
  impl_->make_current();
  const int w = impl_->width, h = impl_->height;
  if (impl_->samples > 1) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, impl_->draw_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, impl_->resolve_fbo);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, impl_->resolve_fbo);
  const std::size_t row = static_cast<std::size_t>(w) * 3;
  out.resize(row * static_cast<std::size_t>(h));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, out.data());
  impl_->bind();
  // GL's rows start at the bottom; images start at the top.
  std::vector<uint8_t> tmp(row);
  for (int y = 0; y < h / 2; ++y) {
    uint8_t* a = out.data() + static_cast<std::size_t>(y) * row;
    uint8_t* b = out.data() + static_cast<std::size_t>(h - 1 - y) * row;
    std::memcpy(tmp.data(), a, row);
    std::memcpy(a, b, row);
    std::memcpy(b, tmp.data(), row);
  }
  gl::check("headless GL: read_rgb");
}

std::string HeadlessContext::gl_renderer() const {
  impl_->make_current();
  return gl::renderer_string();
}

}  // namespace throng::render
