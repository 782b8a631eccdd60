#pragma once
// Coloured triangles in world coordinates: the floor plan and the trails. The geometry is
// built on the CPU each frame (a few hundred triangles; floor_geometry.hpp, trails.hpp) and
// drawn in one call with straight-alpha blending.

#include <cstdint>
#include <vector>

#include "gl.hpp"
#include "throng/render/frame.hpp"

namespace throng::render {

struct ShapeVertex {
  float x = 0, y = 0;  // m
  uint32_t rgba = 0;   // bytes R, G, B, A in memory order
};
static_assert(sizeof(ShapeVertex) == 12);

// Triangles, three vertices each.
class ShapeMesh {
public:
  void clear() {
    vertices_.clear();
    opaque_ = 0;
  }
  // The vertices so far are opaque: drawn without blending (llvmpipe's cheaper path for the
  // floor, which covers most of the framebuffer).
  void end_opaque() { opaque_ = vertices_.size(); }
  [[nodiscard]] std::size_t opaque() const { return opaque_; }
  // An axis-aligned rectangle.
  void rect(float x0, float y0, float x1, float y1, uint32_t rgba);
  // A segment a-b, `width` m wide, extended by half the width at both ends when `caps`.
  void line(float ax, float ay, float bx, float by, float width, uint32_t rgba, bool caps);
  // The outline of a rectangle, `width` m wide, inside it.
  void frame(float x0, float y0, float x1, float y1, float width, uint32_t rgba);
  [[nodiscard]] const std::vector<ShapeVertex>& vertices() const { return vertices_; }

private:
  std::vector<ShapeVertex> vertices_;
  std::size_t opaque_ = 0;
};

// 0xRRGGBB + alpha 0..1 -> ShapeVertex::rgba.
uint32_t rgba_of(uint32_t rgb, float alpha = 1.0f);

class ShapePass {
public:
  ShapePass();
  ~ShapePass();
  ShapePass(const ShapePass&) = delete;
  ShapePass& operator=(const ShapePass&) = delete;
  void draw(const ShapeMesh& mesh, const View2D& view);

private:
  GLuint program_ = 0, vao_ = 0, vbo_ = 0;
  GLint u_center_ = -1, u_scale_ = -1, u_viewport_ = -1;
};

}  // namespace throng::render
