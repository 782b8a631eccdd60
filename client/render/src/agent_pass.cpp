#include "agent_pass.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "palette.hpp"

namespace throng::render {
namespace {

// The quad each instance expands, in units of its own extent (set in the vertex shader).
constexpr float kQuad[] = {-1, -1, 1, -1, -1, 1, 1, 1};

// Per instance the vertex shader works out the disc's radii and colours and how far its
// decorations reach (so llvmpipe shades no more pixels than the disc needs). A disc is
// concentric layers, from outside in (radii in framebuffer pixels):
//
//   outer band  O0..O1   own-leader halo (yellow), followed (white) or remote marker (dashed)
//   team ring   r..R1    the team's colour (R1 < 0: no team)
//   body        0..r     kind's colour; a ghost: faint fill in a dashed rim
//   heading     a dark stroke from 0.2 r to the rim along the heading
//
// The fragment shader is straight-line arithmetic on the distance from the centre: llvmpipe
// runs both sides of a branch, so there are none (only an early discard outside the disc,
// which lets it skip blocks of pixels), and dashes come from octant signs, not atan. It is
// the bulk of a frame's cost at 10k agents, so it stays this small; the PLAIN variant (the
// crowd) has only the body and the heading mark.
//
// Two ways to get the disc's square on screen, the same shading: POINTS (one vertex an agent,
// gl_PointSize; llvmpipe rasterises a point as one rectangle, about twice as fast as an
// instanced quad's two triangles) while discs are small, instanced QUADS when zoomed in past
// the point size limit.
constexpr const char* kVertex = R"(
layout(location = 0) in vec2 a_corner;
layout(location = 1) in vec2 a_pos;
layout(location = 2) in float a_heading;
layout(location = 3) in uvec4 a_attr;  // kind, team, flags, mark
uniform vec2 u_center;
uniform float u_scale;
uniform vec2 u_viewport;  // pixels the clip volume spans (the framebuffer + a margin for points)
uniform float u_radius;
uniform float u_min_radius;
uniform sampler2D u_teams;
#ifndef POINTS
out vec2 v_local;
#endif
// Few varyings: llvmpipe sets each up per point, a cost as large as the shading's.
flat out vec4 v_geom;  // r, R1, O0, O1
flat out vec4 v_mode;  // body alpha, ghost rim (0/1), outer band: 0 solid white, 1 dashed
                       // white, 2 solid yellow; extent
flat out vec2 v_dir;
flat out vec3 v_body;
flat out vec3 v_team;
void main() {
  uint kind = a_attr.x, team = a_attr.y, flags = a_attr.z, mark = a_attr.w;
  float r = max(u_radius * u_scale, u_min_radius);
  if ((flags & 1u) != 0u) r *= 1.15;  // leaders a little larger
  float ring_outer = team != 0u ? r + max(2.0, 0.35 * r) : r;
  vec4 mode = vec4(1.0, 0.0, 0.0, 0.0);
  vec3 body = VIRTUAL;
  if (kind == 1u) {
    body = TRACKED;
    if ((flags & 8u) != 0u) mode.xy = vec2(0.28, 1.0);  // ghost
  }
  bool remote = kind == 2u || (flags & 2u) != 0u;
  if (remote) body = REMOTE;
  vec2 band = vec2(-10.0);
  if ((mark & 1u) != 0u) {
    band = vec2(ring_outer + 1.5, ring_outer + 5.0);
    mode.z = 2.0;
  } else if ((mark & 2u) != 0u) {
    band = vec2(ring_outer + 2.5, ring_outer + 4.5);
  } else if (remote) {
    band = vec2(max(ring_outer + 1.5, r * 1.55), max(ring_outer + 3.5, r * 1.9 + 2.0));
    mode.z = 1.0;
  }
  float extent = max(ring_outer, band.y) + 0.5;  // coverage reaches 0 half a pixel out
  mode.w = extent;
  // The PLAIN draw takes discs with nothing round them, the other the rest; each moves the
  // other's agents out of the clip volume (a point there costs next to nothing). Plain is
  // the crowd: virtual agents in no team, unmarked; people and players are drawn after it,
  // on top.
  bool plain = kind == 0u && !remote && team == 0u && band.x < 0.0;
#ifdef PLAIN
  bool skip = !plain;
#else
  bool skip = plain;
#endif
  v_geom = vec4(r, team != 0u ? ring_outer : -10.0, band);
  v_mode = mode;
  v_dir = vec2(cos(a_heading), sin(a_heading));
  v_body = body;
  v_team = texelFetch(u_teams, ivec2(int(team), 0), 0).rgb;
  vec2 p = (a_pos - u_center) * u_scale;
#ifdef POINTS
  gl_PointSize = 2.0 * extent;
#else
  v_local = a_corner * extent;
  p += v_local;
#endif
  gl_Position = skip ? vec4(-2.0, -2.0, 0.0, 1.0) : vec4(p * 2.0 / u_viewport, 0.0, 1.0);
}
)";

constexpr const char* kFragment = R"(
#ifndef POINTS
in vec2 v_local;
#endif
flat in vec4 v_geom;
flat in vec4 v_mode;
flat in vec2 v_dir;
flat in vec3 v_body;
flat in vec3 v_team;
out vec4 o_color;
void main() {
#ifdef POINTS
  vec2 q = (gl_PointCoord * 2.0 - 1.0) * vec2(v_mode.w, -v_mode.w);  // y up
#else
  vec2 q = v_local;
#endif
  float d = length(q);
  // Outside every layer: llvmpipe skips the rest for a block of pixels all discarded here.
  if (d > v_mode.w) discard;
  float r = v_geom.x;
  float body = clamp(r - d + 0.5, 0.0, 1.0);
  float along = dot(q, v_dir);
  float across = abs(dot(q, vec2(-v_dir.y, v_dir.x)));
  float stroke = clamp(max(0.75, 0.14 * r) - across + 0.5, 0.0, 1.0) *
                 clamp(along - 0.2 * r + 0.5, 0.0, 1.0);
#ifdef PLAIN
  // Most of a crowd: body and heading mark only.
  o_color = vec4(v_body * (1.0 - 0.65 * stroke), 1.0) * body;
#else
  // Eight dashes round the disc: alternate octants (signs and |x| > |y|).
  float dash = float((q.x > 0.0) != (q.y > 0.0) != (abs(q.x) > abs(q.y)));
  // Coverages, antialiased over one pixel.
  float ring = clamp(v_geom.y - d + 0.5, 0.0, 1.0);
  float band = clamp(v_geom.w - d + 0.5, 0.0, 1.0) * clamp(d - v_geom.z + 0.5, 0.0, 1.0) *
               (v_mode.z == 1.0 ? dash : 1.0);
  float rim = v_mode.y * dash * clamp(d - r + max(1.5, 0.22 * r) + 0.5, 0.0, 1.0);
  float body_alpha = max(v_mode.x, max(rim, stroke));
  vec3 body_rgb = v_body * (1.0 - 0.65 * stroke);
  // Premultiplied, inner layers over outer ones.
  vec4 c = vec4(v_mode.z == 2.0 ? OWN : MARKER, 1.0) * band;
  c = mix(c, vec4(v_team, 1.0), ring);
  c = mix(c, vec4(body_rgb, 1.0) * body_alpha, body);
  o_color = c;
#endif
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

AgentPass::Program AgentPass::make(bool points, bool plain) {
  const std::string head = std::string("#version 330 core\n") +
                           (points ? "#define POINTS 1\n" : "") +
                           (plain ? "#define PLAIN 1\n" : "");
  Program p;
  p.id = gl::make_program(points ? "agents (points)" : "agents (quads)",
                          (head + with_colours(kVertex)).c_str(),
                          (head + with_colours(kFragment)).c_str());
  p.center = glGetUniformLocation(p.id, "u_center");
  p.scale = glGetUniformLocation(p.id, "u_scale");
  p.viewport = glGetUniformLocation(p.id, "u_viewport");
  p.radius = glGetUniformLocation(p.id, "u_radius");
  p.min_radius = glGetUniformLocation(p.id, "u_min_radius");
  glUseProgram(p.id);
  glUniform1i(glGetUniformLocation(p.id, "u_teams"), 0);
  return p;
}

AgentPass::AgentPass() {
  for (const bool plain : {false, true}) {
    points_[plain] = make(true, plain);
    quads_[plain] = make(false, plain);
  }
  GLfloat range[2] = {1, 1};
  glGetFloatv(GL_POINT_SIZE_RANGE, range);
  max_point_px_ = range[1];
  GLint dims[2] = {0, 0};
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, dims);
  max_viewport_ = std::min(dims[0], dims[1]);

  glGenBuffers(1, &quad_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, quad_vbo_);
  glBufferData(GL_ARRAY_BUFFER, sizeof kQuad, kQuad, GL_STATIC_DRAW);
  glGenBuffers(1, &instance_vbo_);
  // The instance buffer is AgentInstance itself: x, y at 4, heading at 12, 4 bytes at 16. The
  // points VAO reads it per vertex, the quads VAO per instance.
  for (const bool points : {true, false}) {
    GLuint& vao = points ? points_vao_ : quads_vao_;
    const GLuint divisor = points ? 0 : 1;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    if (!points) {
      glBindBuffer(GL_ARRAY_BUFFER, quad_vbo_);
      glEnableVertexAttribArray(0);
      glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    }
    glBindBuffer(GL_ARRAY_BUFFER, instance_vbo_);
    constexpr auto stride = static_cast<GLsizei>(sizeof(AgentInstance));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(AgentInstance, x)));
    glVertexAttribDivisor(1, divisor);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(AgentInstance, heading)));
    glVertexAttribDivisor(2, divisor);
    glEnableVertexAttribArray(3);
    glVertexAttribIPointer(3, 4, GL_UNSIGNED_BYTE, stride,
                           reinterpret_cast<const void*>(offsetof(AgentInstance, kind)));
    glVertexAttribDivisor(3, divisor);
  }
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
  glDeleteVertexArrays(1, &points_vao_);
  glDeleteVertexArrays(1, &quads_vao_);
  for (const Program& p : points_) glDeleteProgram(p.id);
  for (const Program& p : quads_) glDeleteProgram(p.id);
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
  // The largest square a disc needs (the vertex shader's extent at its most decorated).
  const float r = std::max(palette::kRadiusM * view.px_per_m, palette::kMinRadiusPx) * 1.15f;
  const float extent = std::max(1.35f * r + 5.0f, 1.9f * r + 2.0f) + 2.0f;
  const int margin = static_cast<int>(std::ceil(extent));
  // Points are clipped by their centre: widen the viewport by the largest radius so a disc
  // whose centre is just off the framebuffer still shows its part (GL discards pixels outside
  // the framebuffer anyway).
  const bool points = 2 * extent <= std::min(max_point_px_, kMaxPointPx) &&
                      std::max(view.width, view.height) + 2 * margin <= max_viewport_;
  const int m = points ? margin : 0;
  glViewport(-m, -m, view.width + 2 * m, view.height + 2 * m);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, team_tex_);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // the fragment shader writes premultiplied
  if (points) glEnable(GL_PROGRAM_POINT_SIZE);
  glBindVertexArray(points ? points_vao_ : quads_vao_);
  const auto count = static_cast<GLsizei>(agents.size());
  // Two draws over the same buffer: plain discs (the bulk of a crowd) with the cheap shader,
  // then the decorated ones (people, players, teams) with the full one, on top.
  for (const bool plain : {true, false}) {
    const Program& p = points ? points_[plain] : quads_[plain];
    glUseProgram(p.id);
    glUniform2f(p.center, view.center_x, view.center_y);
    glUniform1f(p.scale, view.px_per_m);
    glUniform2f(p.viewport, static_cast<float>(view.width + 2 * m),
                static_cast<float>(view.height + 2 * m));
    glUniform1f(p.radius, palette::kRadiusM);
    glUniform1f(p.min_radius, palette::kMinRadiusPx);
    if (points)
      glDrawArrays(GL_POINTS, 0, count);
    else
      glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, count);
  }
  glBindVertexArray(0);
  glViewport(0, 0, view.width, view.height);
}

}  // namespace throng::render
