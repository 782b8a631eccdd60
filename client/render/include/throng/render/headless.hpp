#pragma once
// A GL 3.3 core context with no display: EGL on Mesa's surfaceless platform (llvmpipe when
// there is no GPU; no X, no Wayland), drawing into an offscreen framebuffer object that is
// multisampled and resolved when read. For screenshots, recordings, tests and the benchmark.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace throng::render {

// The context is made current on the creating thread and stays current there; create, draw
// and read on one thread.
class HeadlessContext {
public:
  // width, height: 1..16384 pixels; msaa_samples: 0 or 1 (none) up to the driver's maximum.
  // Throws RenderError (no EGL, no surfaceless platform, no GL 3.3 core, framebuffer refused).
  HeadlessContext(int width, int height, int msaa_samples = 4);
  ~HeadlessContext();
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;

  void resize(int width, int height);  // throws RenderError for sizes out of range
  void bind();  // the offscreen framebuffer becomes the draw target (and the context current)
  [[nodiscard]] int width() const;
  [[nodiscard]] int height() const;
  // The last frame drawn, RGB8, top row first, width*height*3 bytes (resolves MSAA).
  void read_rgb(std::vector<uint8_t>& out);
  [[nodiscard]] std::string gl_renderer() const;  // GL_RENDERER ("llvmpipe (LLVM 15.0.6...)")

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace throng::render
