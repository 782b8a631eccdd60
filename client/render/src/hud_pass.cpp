#include "hud_pass.hpp"

#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cstdint>
#include <string>

#include "floor_geometry.hpp"
#include "palette.hpp"
#include "throng/render/camera.hpp"

namespace throng::render {
namespace {

constexpr const char* kVertex = R"(#version 330 core
layout(location = 0) in vec2 a_pos;
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_color;
uniform mat4 u_proj;
out vec2 v_uv;
out vec4 v_color;
void main() {
  v_uv = a_uv;
  v_color = a_color;
  gl_Position = u_proj * vec4(a_pos, 0.0, 1.0);
}
)";

constexpr const char* kFragment = R"(#version 330 core
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_tex;
out vec4 o_color;
void main() { o_color = v_color * texture(u_tex, v_uv); }
)";

constexpr float kSmallPx = 13.0f;  // ProggyClean's design size: crisp
constexpr float kLargePx = 39.0f;  // the overlay line, three times as tall

ImU32 colour(uint32_t rgb, float alpha = 1.0f) {
  const palette::Rgb c = palette::from_hex(rgb);
  return ImGui::ColorConvertFloat4ToU32(ImVec4(c.r, c.g, c.b, alpha));
}

ImVec4 colour4(uint32_t rgb) {
  const palette::Rgb c = palette::from_hex(rgb);
  return ImVec4(c.r, c.g, c.b, 1.0f);
}

// The built-in font covers Latin-1 only: spell out the ellipsis the client's status uses.
std::string printable(std::string s) {
  const std::string ellipsis = "\xE2\x80\xA6";
  for (std::size_t at = s.find(ellipsis); at != std::string::npos; at = s.find(ellipsis, at))
    s.replace(at, ellipsis.size(), "...");
  return s;
}

}  // namespace

HudPass::HudPass() {
  ImGuiContext* previous = ImGui::GetCurrentContext();
  context_ = ImGui::CreateContext();
  ImGui::SetCurrentContext(context_);
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // nothing on disk
  io.LogFilename = nullptr;
  io.BackendRendererName = "throng_render";
  io.BackendFlags |= ImGuiBackendFlags_RendererHasVtxOffset;
  ImFontConfig small_cfg;
  small_cfg.SizePixels = kSmallPx;
  small_ = io.Fonts->AddFontDefault(&small_cfg);
  ImFontConfig large_cfg;
  large_cfg.SizePixels = kLargePx;
  large_ = io.Fonts->AddFontDefault(&large_cfg);
  unsigned char* pixels = nullptr;
  int w = 0, h = 0;
  io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);

  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 4.0f;
  style.WindowBorderSize = 1.0f;
  style.Colors[ImGuiCol_WindowBg] = ImVec4(0.10f, 0.12f, 0.15f, 0.82f);
  style.Colors[ImGuiCol_Border] = ImVec4(0.48f, 0.52f, 0.58f, 0.6f);

  try {
    program_ = gl::make_program("hud", kVertex, kFragment);
  } catch (...) {
    ImGui::DestroyContext(context_);
    ImGui::SetCurrentContext(previous);
    throw;
  }
  u_proj_ = glGetUniformLocation(program_, "u_proj");
  glUseProgram(program_);
  glUniform1i(glGetUniformLocation(program_, "u_tex"), 0);

  glGenTextures(1, &font_tex_);
  glBindTexture(GL_TEXTURE_2D, font_tex_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, pixels);
  io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(font_tex_)));
  io.Fonts->ClearTexData();  // the texture has it

  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(1, &vbo_);
  glGenBuffers(1, &ebo_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert),
                        reinterpret_cast<const void*>(offsetof(ImDrawVert, pos)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert),
                        reinterpret_cast<const void*>(offsetof(ImDrawVert, uv)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(ImDrawVert),
                        reinterpret_cast<const void*>(offsetof(ImDrawVert, col)));
  glBindVertexArray(0);
  ImGui::SetCurrentContext(previous);
  gl::check("renderer: HUD set-up");
}

HudPass::~HudPass() {
  glDeleteBuffers(1, &ebo_);
  glDeleteBuffers(1, &vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteTextures(1, &font_tex_);
  glDeleteProgram(program_);
  ImGui::DestroyContext(context_);
}

void HudPass::draw(const Frame& frame) {
  const View2D& view = frame.view;
  const Hud& hud = frame.hud;
  const bool zones = frame.plan != nullptr && !frame.plan->zones.empty();
  panel_right_px_ = 0;
  if (!zones && !hud.visible && hud.overlay.empty()) return;  // nothing to lay out

  ImGuiContext* previous = ImGui::GetCurrentContext();
  ImGui::SetCurrentContext(context_);
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(static_cast<float>(view.width), static_cast<float>(view.height));
  const double dt = frame.time_s - last_time_;
  io.DeltaTime = dt > 1e-4 && dt < 10 ? static_cast<float>(dt) : 1.0f / 60.0f;
  last_time_ = frame.time_s;
  // ImGui sizes an auto-resizing window from the frame before and hides it on its first: the
  // first time, lay out once unseen so a single headless frame (a PNG) shows the HUD.
  if (!laid_out_) {
    ImGui::NewFrame();
    layout(frame);
    ImGui::EndFrame();
    laid_out_ = true;
  }
  ImGui::NewFrame();
  layout(frame);
  ImGui::Render();
  render_draw_data(view.width, view.height);
  ImGui::SetCurrentContext(previous);
}

void HudPass::layout(const Frame& frame) {
  const View2D& view = frame.view;
  const Hud& hud = frame.hud;
  const bool zones = frame.plan != nullptr && !frame.plan->zones.empty();
  ImGuiIO& io = ImGui::GetIO();

  if (zones) {
    // Names inside each zone's top-left corner, in the zone's colour (under the HUD panel).
    ImDrawList* list = ImGui::GetBackgroundDrawList();
    for (const FloorPlan::Zone& z : frame.plan->zones) {
      const Pixel at = world_to_pixel(view, z.min_x, z.max_y);
      const std::string name = printable(z.name);
      list->AddText(small_, kSmallPx, ImVec2(at.x + 4, at.y + 3),
                    colour(zone_colour(zone_kind(z.name)), 0.95f), name.c_str());
    }
  }

  if (hud.visible) {
    ImGui::SetNextWindowPos(ImVec2(10, 10));
    ImGui::Begin("hud", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                     ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav);
    ImGui::PushFont(small_);
    ImGui::Text("%.0f fps   RTT %.1f ms   snapshot %.0f ms   %.0f kbit/s", hud.fps, hud.rtt_ms,
                hud.snapshot_age_ms, hud.kbps);
    ImGui::TextColored(colour4(palette::kVirtual), "virtual %u", hud.virtual_agents);
    ImGui::SameLine();
    ImGui::TextColored(colour4(palette::kTracked), "tracked %u", hud.tracked_agents);
    ImGui::SameLine();
    ImGui::TextColored(colour4(palette::kGhost), "ghosts %u", hud.ghosts);
    ImGui::SameLine();
    ImGui::TextColored(colour4(palette::kRemote), "remote %u", hud.remote_agents);
    ImGui::Text("people %u%s%s", hud.people, hud.mode.empty() ? "" : "   mode ",
                printable(hud.mode).c_str());
    for (const HudTeam& t : hud.scores) {
      uint32_t rgb = 0xE0E0E0;
      if (frame.plan != nullptr)
        for (const FloorPlan::Team& pt : frame.plan->teams)
          if (pt.id == t.id) rgb = pt.color_rgb;
      ImGui::TextColored(colour4(rgb), "%s  %d", printable(t.name).c_str(), t.score);
    }
    if (!hud.status.empty()) ImGui::TextUnformatted(printable(hud.status).c_str());
    const std::size_t first = hud.lines.size() > 6 ? hud.lines.size() - 6 : 0;
    for (std::size_t i = first; i < hud.lines.size(); ++i)
      ImGui::TextDisabled("%s", printable(hud.lines[i]).c_str());
    ImGui::PopFont();
    panel_right_px_ = ImGui::GetWindowPos().x + ImGui::GetWindowSize().x;
    ImGui::End();
  }

  if (!hud.overlay.empty()) {
    // A dark band across the middle and the line centred on it, above everything.
    const std::string text = printable(hud.overlay);
    const ImVec2 size = large_->CalcTextSizeA(kLargePx, FLT_MAX, 0.0f, text.c_str());
    const float cx = 0.5f * io.DisplaySize.x, cy = 0.5f * io.DisplaySize.y;
    ImDrawList* list = ImGui::GetForegroundDrawList();
    list->AddRectFilled(ImVec2(cx - 0.5f * size.x - 24, cy - 0.5f * size.y - 14),
                        ImVec2(cx + 0.5f * size.x + 24, cy + 0.5f * size.y + 14),
                        IM_COL32(0, 0, 0, 170), 8.0f);
    list->AddText(large_, kLargePx, ImVec2(cx - 0.5f * size.x, cy - 0.5f * size.y),
                  IM_COL32(255, 255, 255, 255), text.c_str());
  }
}

void HudPass::render_draw_data(int width, int height) {
  const ImDrawData* data = ImGui::GetDrawData();
  if (data == nullptr || data->CmdListsCount == 0) return;
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glEnable(GL_SCISSOR_TEST);
  const float l = data->DisplayPos.x, r = l + data->DisplaySize.x;
  const float t = data->DisplayPos.y, b = t + data->DisplaySize.y;
  const float proj[16] = {2 / (r - l), 0, 0, 0,  0, 2 / (t - b),       0,
                          0,           0, 0, -1, 0, (r + l) / (l - r), (t + b) / (b - t),
                          0,           1};
  glUseProgram(program_);
  glUniformMatrix4fv(u_proj_, 1, GL_FALSE, proj);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  constexpr GLenum index_type = sizeof(ImDrawIdx) == 2 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_INT;
  for (int n = 0; n < data->CmdListsCount; ++n) {
    const ImDrawList* list = data->CmdLists[n];
    glBufferData(
        GL_ARRAY_BUFFER,
        static_cast<GLsizeiptr>(list->VtxBuffer.Size) * static_cast<GLsizeiptr>(sizeof(ImDrawVert)),
        list->VtxBuffer.Data, GL_STREAM_DRAW);
    glBufferData(
        GL_ELEMENT_ARRAY_BUFFER,
        static_cast<GLsizeiptr>(list->IdxBuffer.Size) * static_cast<GLsizeiptr>(sizeof(ImDrawIdx)),
        list->IdxBuffer.Data, GL_STREAM_DRAW);
    for (int c = 0; c < list->CmdBuffer.Size; ++c) {
      const ImDrawCmd& cmd = list->CmdBuffer[c];
      if (cmd.UserCallback != nullptr || cmd.ElemCount == 0) continue;
      const float x0 = std::max(cmd.ClipRect.x - l, 0.0f), y0 = std::max(cmd.ClipRect.y - t, 0.0f);
      const float x1 = std::min(cmd.ClipRect.z - l, static_cast<float>(width));
      const float y1 = std::min(cmd.ClipRect.w - t, static_cast<float>(height));
      if (x1 <= x0 || y1 <= y0) continue;
      // Scissor boxes start at the bottom-left in GL.
      glScissor(static_cast<GLint>(x0), static_cast<GLint>(static_cast<float>(height) - y1),
                static_cast<GLsizei>(x1 - x0), static_cast<GLsizei>(y1 - y0));
      glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(reinterpret_cast<intptr_t>(cmd.GetTexID())));
      glDrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(cmd.ElemCount), index_type,
                               reinterpret_cast<const void*>(cmd.IdxOffset * sizeof(ImDrawIdx)),
                               static_cast<GLint>(cmd.VtxOffset));
    }
  }
  glBindVertexArray(0);
  glDisable(GL_SCISSOR_TEST);
}

}  // namespace throng::render
