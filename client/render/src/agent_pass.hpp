#pragma once
// Every agent as a disc with a heading mark: the AgentInstance array is uploaded once as it is
// (20 bytes an agent) and two draws over it do the rest (the crowd with a cheap shader, then
// people, players and teams on top), so the CPU cost per agent is the copy. Team ring colours
// come from a 256-entry texture indexed by team id.

#include <span>
#include <vector>

#include "gl.hpp"
#include "throng/render/frame.hpp"

namespace throng::render {

class AgentPass {
public:
  AgentPass();
  ~AgentPass();
  AgentPass(const AgentPass&) = delete;
  AgentPass& operator=(const AgentPass&) = delete;

  void set_teams(const std::vector<FloorPlan::Team>& teams);  // uploads only on change
  void draw(std::span<const AgentInstance> agents, const View2D& view);

  // Discs up to this size (px) are drawn as points, larger ones as instanced quads.
  static constexpr float kMaxPointPx = 128.0f;

private:
  struct Program {
    GLuint id = 0;
    GLint center = -1, scale = -1, viewport = -1, radius = -1, min_radius = -1;
  };
  static Program make(bool points, bool plain);
  Program points_[2], quads_[2];  // [plain]
  GLuint points_vao_ = 0, quads_vao_ = 0, quad_vbo_ = 0, instance_vbo_ = 0, team_tex_ = 0;
  float max_point_px_ = 1;
  int max_viewport_ = 0;
  std::size_t capacity_ = 0;         // instances the buffer holds
  std::vector<uint32_t> team_rgba_;  // what the texture holds
};

}  // namespace throng::render
