// The passes in order, each into the bound framebuffer:
//
//   clear (background) -> floor plan (shapes) -> trails (shapes) -> agents (instanced)
//     -> zone names, HUD, overlay (ImGui draw lists)

#include "throng/render/renderer.hpp"

#include <algorithm>
#include <cmath>

#include "agent_pass.hpp"
#include "floor_geometry.hpp"
#include "gl.hpp"
#include "hud_pass.hpp"
#include "palette.hpp"
#include "shape_pass.hpp"
#include "trails.hpp"

namespace throng::render {

struct Renderer::Impl {
  explicit Impl(const RendererOptions& options)
      : trails(std::clamp(options.trail_seconds, 0.0f, 60.0f)) {}
  AgentPass agents;
  ShapePass shapes;
  HudPass hud;
  Trails trails;
  ShapeMesh mesh;  // kept: its storage is reused every frame
};

Renderer::Renderer(const RendererOptions& options) {
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33)
    throw RenderError("renderer: needs OpenGL 3.3 core, the context has " + std::to_string(major) +
                      "." + std::to_string(minor));
  impl_ = std::make_unique<Impl>(options);
}

Renderer::~Renderer() = default;

float Renderer::hud_right_px() const {
  return impl_->hud.panel_right_px();
}

void Renderer::draw(const Frame& frame) {
  const View2D& view = frame.view;
  if (view.width < 1 || view.height < 1 || !(view.px_per_m > 0) || !std::isfinite(view.px_per_m) ||
      !std::isfinite(view.center_x) || !std::isfinite(view.center_y))
    return;  // nothing sensible to show; the caller's camera maths never gives this
  Impl& r = *impl_;
  glViewport(0, 0, view.width, view.height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  const palette::Rgb bg = palette::from_hex(palette::kBackground);
  glClearColor(bg.r, bg.g, bg.b, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);

  r.mesh.clear();
  if (frame.plan != nullptr) build_floor(*frame.plan, view, r.mesh);
  if (frame.trails) {
    r.trails.update(frame.agents, frame.time_s);
    r.trails.build(frame.time_s, std::max(0.08f, 2.0f / view.px_per_m), r.mesh);
  } else {
    r.trails.clear();
  }
  r.shapes.draw(r.mesh, view);

  static const std::vector<FloorPlan::Team> kNoTeams;
  r.agents.set_teams(frame.plan != nullptr ? frame.plan->teams : kNoTeams);  // no copy
  r.agents.draw(frame.agents, view);

  r.hud.draw(frame);
  glDisable(GL_BLEND);
}

}  // namespace throng::render
