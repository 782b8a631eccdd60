#include "shape_pass.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace throng::render {
namespace {

constexpr const char* kVertex = R"(#version 330 core
layout(location = 0) in vec2 a_pos;
layout(location = 1) in vec4 a_color;
uniform vec2 u_center;
uniform float u_scale;
uniform vec2 u_viewport;
out vec4 v_color;
void main() {
  v_color = a_color;
  gl_Position = vec4((a_pos - u_center) * u_scale * 2.0 / u_viewport, 0.0, 1.0);
}
)";

constexpr const char* kFragment = R"(#version 330 core
in vec4 v_color;
out vec4 o_color;
void main() { o_color = v_color; }
)";

}  // namespace

uint32_t rgba_of(uint32_t rgb, float alpha) {
  const auto a = static_cast<uint32_t>(std::lround(std::clamp(alpha, 0.0f, 1.0f) * 255.0f));
  return ((rgb >> 16) & 0xFF) | (rgb & 0xFF00) | ((rgb & 0xFF) << 16) | a << 24;
}

void ShapeMesh::rect(float x0, float y0, float x1, float y1, uint32_t rgba) {
  vertices_.insert(vertices_.end(), {{x0, y0, rgba},
                                     {x1, y0, rgba},
                                     {x1, y1, rgba},
                                     {x0, y0, rgba},
                                     {x1, y1, rgba},
                                     {x0, y1, rgba}});
}

void ShapeMesh::line(float ax, float ay, float bx, float by, float width, uint32_t rgba,
                     bool caps) {
  float dx = bx - ax, dy = by - ay;
  const float length = std::sqrt(dx * dx + dy * dy);
  if (!(length > 1e-6f)) {
    if (caps) rect(ax - width / 2, ay - width / 2, ax + width / 2, ay + width / 2, rgba);
    return;
  }
  dx /= length;
  dy /= length;
  const float h = width / 2;
  if (caps) {
    ax -= dx * h, ay -= dy * h;
    bx += dx * h, by += dy * h;
  }
  const float nx = -dy * h, ny = dx * h;
  vertices_.insert(vertices_.end(), {{ax + nx, ay + ny, rgba},
                                     {ax - nx, ay - ny, rgba},
                                     {bx - nx, by - ny, rgba},
                                     {ax + nx, ay + ny, rgba},
                                     {bx - nx, by - ny, rgba},
                                     {bx + nx, by + ny, rgba}});
}

void ShapeMesh::frame(float x0, float y0, float x1, float y1, float width, uint32_t rgba) {
  const float w = std::min({width, (x1 - x0) / 2, (y1 - y0) / 2});
  if (!(w > 0)) return;
  rect(x0, y0, x1, y0 + w, rgba);
  rect(x0, y1 - w, x1, y1, rgba);
  rect(x0, y0 + w, x0 + w, y1 - w, rgba);
  rect(x1 - w, y0 + w, x1, y1 - w, rgba);
}

ShapePass::ShapePass() {
  program_ = gl::make_program("shapes", kVertex, kFragment);
  u_center_ = glGetUniformLocation(program_, "u_center");
  u_scale_ = glGetUniformLocation(program_, "u_scale");
  u_viewport_ = glGetUniformLocation(program_, "u_viewport");
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(1, &vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(ShapeVertex),
                        reinterpret_cast<const void*>(offsetof(ShapeVertex, x)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(ShapeVertex),
                        reinterpret_cast<const void*>(offsetof(ShapeVertex, rgba)));
  glBindVertexArray(0);
  gl::check("renderer: shape pass set-up");
}

ShapePass::~ShapePass() {
  glDeleteBuffers(1, &vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(program_);
}

void ShapePass::draw(const ShapeMesh& mesh, const View2D& view) {
  const auto& v = mesh.vertices();
  if (v.empty()) return;
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(ShapeVertex)), v.data(),
               GL_STREAM_DRAW);
  glUseProgram(program_);
  glUniform2f(u_center_, view.center_x, view.center_y);
  glUniform1f(u_scale_, view.px_per_m);
  glUniform2f(u_viewport_, static_cast<float>(view.width), static_cast<float>(view.height));
  glBindVertexArray(vao_);
  const auto opaque = static_cast<GLsizei>(mesh.opaque());
  if (opaque > 0) {
    glDisable(GL_BLEND);
    glDrawArrays(GL_TRIANGLES, 0, opaque);
  }
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(GL_TRIANGLES, opaque, static_cast<GLsizei>(v.size()) - opaque);
  glBindVertexArray(0);
}

}  // namespace throng::render
