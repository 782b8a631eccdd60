#pragma once
// Short trails behind tracked people and remote players: a few seconds of positions per agent
// id, aged by the frame's render time. Only these kinds get a trail (a few dozen agents), so
// the crowd costs nothing here beyond one pass over the kinds while trails are on.

#include <cstdint>
#include <deque>
#include <span>
#include <unordered_map>

#include "shape_pass.hpp"
#include "throng/render/frame.hpp"

namespace throng::render {

class Trails {
public:
  static constexpr std::size_t kMaxTrails = 4096;  // agents with a trail at once
  static constexpr double kMinStep_s = 0.025;      // at most this often a new point (30 fps: all)

  explicit Trails(float seconds) : seconds_(seconds) {}
  // Appends the agents' positions at `time_s`; forgets agents missing from `agents` and
  // points older than the trail length. A time that goes back starts over.
  void update(std::span<const AgentInstance> agents, double time_s);
  void clear() { trails_.clear(); }
  [[nodiscard]] std::size_t size() const { return trails_.size(); }
  // Fading strips, `width_m` wide, newest opaque.
  void build(double time_s, float width_m, ShapeMesh& mesh) const;

  static bool has_trail(const AgentInstance& a);

private:
  struct Point {
    float x, y;
    double t;
  };
  struct Trail {
    std::deque<Point> points;
    double seen = 0;
    bool remote = false;
  };
  float seconds_;
  double last_time_ = -1e300;
  std::unordered_map<uint32_t, Trail> trails_;
};

}  // namespace throng::render
