#pragma once
// The renderer: draws a Frame (frame.hpp) with OpenGL 3.3 core into whatever framebuffer is
// bound: the floor plan, every agent in one instanced draw, trails, zone names, the HUD and
// the overlay text. The same code runs in a GLFW window (window.hpp) and headless on EGL
// (headless.hpp). docs/render.md describes the look and its colours.

#include <memory>

#include "throng/render/frame.hpp"

namespace throng::render {

struct RendererOptions {
  float trail_seconds = 2.0f;  // how far back a trail reaches (s), 0..60
};

// Needs a current GL 3.3 core context on the calling thread, for its whole life; throws
// RenderError when the context lacks something it needs (a shader that does not compile).
// Not thread-safe: one thread draws.
class Renderer {
public:
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();  // frees its GL objects (the context must still be current)
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Draws into the bound framebuffer over 0,0..view.width,view.height (glViewport is set).
  void draw(const Frame& frame);
  // Right edge (framebuffer pixels) of the HUD panel the last draw showed at the top left;
  // 0 when it showed none. A camera can keep the floor clear of it (fit_view_beside).
  [[nodiscard]] float hud_right_px() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace throng::render
