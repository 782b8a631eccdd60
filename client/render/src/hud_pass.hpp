#pragma once
// Text over the scene with Dear ImGui's core (layout and its built-in ProggyClean font atlas)
// and our own GL 3.3 draw-data renderer, so no ImGui backend or GL loader is involved:
// zone names at their zones, the HUD panel top-left, and a large centred overlay line.

#include "gl.hpp"
#include "throng/render/frame.hpp"

struct ImGuiContext;
struct ImFont;

namespace throng::render {

class HudPass {
public:
  HudPass();
  ~HudPass();
  HudPass(const HudPass&) = delete;
  HudPass& operator=(const HudPass&) = delete;
  void draw(const Frame& frame);
  // Right edge (framebuffer pixels) of the HUD panel in the last frame drawn; 0: no panel.
  [[nodiscard]] float panel_right_px() const { return panel_right_px_; }

private:
  void layout(const Frame& frame);  // between NewFrame and Render
  void render_draw_data(int width, int height);
  ImGuiContext* context_ = nullptr;
  ImFont* small_ = nullptr;
  ImFont* large_ = nullptr;
  GLuint program_ = 0, vao_ = 0, vbo_ = 0, ebo_ = 0, font_tex_ = 0;
  GLint u_proj_ = -1;
  double last_time_ = 0;
  bool laid_out_ = false;
  float panel_right_px_ = 0;
};

}  // namespace throng::render
