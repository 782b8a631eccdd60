#include "agent_pass.hpp"

#include <cmath>
#include <cstddef>
#include <string>

#include "palette.hpp"

namespace throng::render {
namespace {

// The quad each instance expands, in units of its own extent (set in the vertex shader).
constexpr float kQuad[] = {-1, -1, 1, -1, -1, 1, 1, 1};

// Per instance the vertex shader picks the body colour and how far the disc's decorations
// reach (so llvmpipe shades no more pixels than the disc needs); the fragment shader layers,
// back to front: outer marker, own-leader halo, team ring, body, heading mark.
constexpr const char* kVertex = R"(#version 330 core
layout(location = 0) in vec2 a_corner;
layout(location = 1) in vec2 a_pos;
layout(location = 2) in float a_heading;
layout(location = 3) in uvec4 a_attr;  // kind, team, flags, mark
uniform vec2 u_center;
uniform float u_scale;
uniform vec2 u_viewport;
uniform float u_radius;
uniform float u_min_radius;
uniform sampler2D u_teams;
out vec2 v_local;
flat out float v_r;
flat out float v_ring;
flat out vec2 v_dir;
flat out vec3 v_body;
flat out vec3 v_team;
flat out uint v_style;
void main() {
  uint kind = a_attr.x, team = a_attr.y, flags = a_attr.z, mark = a_attr.w;
  float r = max(u_radius * u_scale, u_min_radius);
  if ((flags & 1u) != 0u) r *= 1.15;  // leaders a little larger
  float ring = max(2.0, 0.35 * r);
  float extent = r + 1.0;
  uint style = 0u;
  vec3 body = VIRTUAL;
  if (kind == 1u) {
    body = TRACKED;
    if ((flags & 8u) != 0u) style |= 1u;  // ghost
  }
  if (kind == 2u || (flags & 2u) != 0u) {
    body = REMOTE;
    style |= 4u;
    extent = r * 1.9 + 3.0;
  }
  if (team != 0u) {
    style |= 2u;
    extent = max(extent, r + ring + 1.0);
  }
  if ((mark & 1u) != 0u) { style |= 8u; extent = max(extent, r + ring + 6.0); }
  if ((mark & 2u) != 0u) { style |= 16u; extent = max(extent, r + ring + 9.0); }
  v_local = a_corner * extent;
  v_r = r;
  v_ring = ring;
  v_dir = vec2(cos(a_heading), sin(a_heading));
  v_body = body;
  v_team = texelFetch(u_teams, ivec2(int(team), 0), 0).rgb;
  v_style = style;
  vec2 p = (a_pos - u_center) * u_scale + v_local;
  gl_Position = vec4(p * 2.0 / u_viewport, 0.0, 1.0);
}
)";

constexpr const char* kFragment = R"(#version 330 core
in vec2 v_local;
flat in float v_r;
flat in float v_ring;
flat in vec2 v_dir;
flat in vec3 v_body;
flat in vec3 v_team;
flat in uint v_style;
out vec4 o_color;
vec4 acc = vec4(0.0);  // premultiplied
void over(vec3 c, float a) { acc = vec4(c * a, a) + acc * (1.0 - a); }
// Coverage of the annulus inner..outer (pixels), antialiased over one pixel.
float band(float d, float inner, float outer) {
  return clamp(outer - d + 0.5, 0.0, 1.0) * clamp(d - inner + 0.5, 0.0, 1.0);
}
float dashes(int n) {
  float t = atan(v_local.y, v_local.x) * (float(n) / 6.2831853);
  return step(0.5, fract(t));
}
void main() {
  float d = length(v_local);
  float r = v_r;
  float outer = r;
  if ((v_style & 2u) != 0u) outer = r + v_ring;
  if ((v_style & 16u) != 0u) over(MARKER, band(d, outer + 6.0, outer + 8.0));
  if ((v_style & 8u) != 0u) over(OWN, band(d, outer + 1.5, outer + 5.0));
  if ((v_style & 4u) != 0u) over(MARKER, band(d, r * 1.55, r * 1.9 + 2.0) * dashes(8));
  if ((v_style & 2u) != 0u) over(v_team, band(d, r - 0.5, outer));
  if ((v_style & 1u) != 0u) {
    // A ghost: a faint fill inside a dashed rim, so a lost person reads as "still here?".
    over(v_body, 0.28 * band(d, -1.0, r));
    over(v_body, band(d, r - max(1.5, 0.22 * r), r) * dashes(10));
  } else {
    over(v_body, band(d, -1.0, r));
  }
  // Heading: a dark stroke from near the centre to the rim.
  float along = dot(v_local, v_dir);
  float across = abs(dot(v_local, vec2(-v_dir.y, v_dir.x)));
  float w = max(0.75, 0.14 * r);
  float stroke = clamp(w - across + 0.5, 0.0, 1.0) * step(0.2 * r, along) * step(along, r - 0.5);
  over(v_body * 0.35, stroke * ((v_style & 1u) != 0u ? 0.8 : 1.0));
  if (acc.a < 0.004) discard;
  o_color = acc;
}
)";

std::string vec3_of(uint32_t rgb) {
  const palette::Rgb c = palette::from_hex(rgb);
  return "vec3(" + std::to_string(c.r) + ", " + std::to_string(c.g) + ", " + std::to_string(c.b) +
         ")";
}

// Replaces each NAME in `src` with its colour literal (the palette lives in palette.hpp only).
std::string with_colours(std::string src) {
  const std::pair<const char*, uint32_t> names[] = {{"VIRTUAL", palette::kVirtual},
                                                    {"TRACKED", palette::kTracked},
                                                    {"REMOTE", palette::kRemote},
                                                    {"MARKER", palette::kMarker},
                                                    {"OWN", palette::kOwnLeader}};
  for (const auto& [name, rgb] : names) {
    const std::string key = name, value = vec3_of(rgb);
    for (std::size_t at = src.find(key); at != std::string::npos; at = src.find(key, at)) {
      src.replace(at, key.size(), value);
      at += value.size();
    }
  }
  return src;
}

// Team ids without an entry in the plan still get a distinct colour: hues a golden angle apart.
uint32_t fallback_team_colour(unsigned id) {
  const float h = std::fmod(static_cast<float>(id) * 0.618034f, 1.0f) * 6.0f;
  const float x = 1.0f - std::fabs(std::fmod(h, 2.0f) - 1.0f);
  float r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0:
      r = 1, g = x;
      break;
    case 1:
      r = x, g = 1;
      break;
    case 2:
      g = 1, b = x;
      break;
    case 3:
      g = x, b = 1;
      break;
    case 4:
      r = x, b = 1;
      break;
    default:
      r = 1, b = x;
      break;
  }
  auto byte = [](float v) { return static_cast<uint32_t>(std::lround(40.0f + v * 215.0f)); };
  return byte(r) | byte(g) << 8 | byte(b) << 16 | 0xFF000000u;  // RGBA8 in memory order
}

}  // namespace

AgentPass::AgentPass() {
  program_ =
      gl::make_program("agents", with_colours(kVertex).c_str(), with_colours(kFragment).c_str());
  u_center_ = glGetUniformLocation(program_, "u_center");
  u_scale_ = glGetUniformLocation(program_, "u_scale");
  u_viewport_ = glGetUniformLocation(program_, "u_viewport");
  u_radius_ = glGetUniformLocation(program_, "u_radius");
  u_min_radius_ = glGetUniformLocation(program_, "u_min_radius");
  glUseProgram(program_);
  glUniform1i(glGetUniformLocation(program_, "u_teams"), 0);

  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(1, &quad_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, quad_vbo_);
  glBufferData(GL_ARRAY_BUFFER, sizeof kQuad, kQuad, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);

  // The instance buffer is AgentInstance itself: x, y at 4, heading at 12, 4 bytes at 16.
  glGenBuffers(1, &instance_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, instance_vbo_);
  constexpr auto stride = static_cast<GLsizei>(sizeof(AgentInstance));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(offsetof(AgentInstance, x)));
  glVertexAttribDivisor(1, 1);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(offsetof(AgentInstance, heading)));
  glVertexAttribDivisor(2, 1);
  glEnableVertexAttribArray(3);
  glVertexAttribIPointer(3, 4, GL_UNSIGNED_BYTE, stride,
                         reinterpret_cast<const void*>(offsetof(AgentInstance, kind)));
  glVertexAttribDivisor(3, 1);
  glBindVertexArray(0);

  glGenTextures(1, &team_tex_);
  glBindTexture(GL_TEXTURE_2D, team_tex_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  set_teams({});
  gl::check("renderer: agent pass set-up");
}

AgentPass::~AgentPass() {
  glDeleteTextures(1, &team_tex_);
  glDeleteBuffers(1, &instance_vbo_);
  glDeleteBuffers(1, &quad_vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(program_);
}

void AgentPass::set_teams(const std::vector<FloorPlan::Team>& teams) {
  std::vector<uint32_t> rgba(256);
  for (unsigned id = 0; id < 256; ++id) rgba[id] = fallback_team_colour(id);
  for (const FloorPlan::Team& t : teams) {
    const uint32_t c = t.color_rgb;
    rgba[t.id] = ((c >> 16) & 0xFF) | (c & 0xFF00) | ((c & 0xFF) << 16) | 0xFF000000u;
  }
  if (rgba == team_rgba_) return;
  team_rgba_ = std::move(rgba);
  glBindTexture(GL_TEXTURE_2D, team_tex_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 256, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, team_rgba_.data());
}

void AgentPass::draw(std::span<const AgentInstance> agents, const View2D& view) {
  if (agents.empty()) return;
  glBindBuffer(GL_ARRAY_BUFFER, instance_vbo_);
  const auto bytes = static_cast<GLsizeiptr>(agents.size_bytes());
  if (agents.size() > capacity_ || agents.size() * 4 < capacity_) {
    capacity_ = agents.size();
    glBufferData(GL_ARRAY_BUFFER, bytes, agents.data(), GL_STREAM_DRAW);
  } else {
    // Orphan the old storage so the driver need not wait for the previous frame's draw.
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(capacity_ * sizeof(AgentInstance)),
                 nullptr, GL_STREAM_DRAW);
    glBufferSubData(GL_ARRAY_BUFFER, 0, bytes, agents.data());
  }
  glUseProgram(program_);
  glUniform2f(u_center_, view.center_x, view.center_y);
  glUniform1f(u_scale_, view.px_per_m);
  glUniform2f(u_viewport_, static_cast<float>(view.width), static_cast<float>(view.height));
  glUniform1f(u_radius_, palette::kRadiusM);
  glUniform1f(u_min_radius_, palette::kMinRadiusPx);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, team_tex_);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // the fragment shader writes premultiplied
  glBindVertexArray(vao_);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(agents.size()));
  glBindVertexArray(0);
}

}  // namespace throng::render
