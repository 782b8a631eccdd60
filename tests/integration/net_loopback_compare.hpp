#pragma once
// What "a client holds the server's world" means now that kept agents' velocities are derived
// on the wire (protocol/SPEC.md §5.1, §5.4): the decoded view has the published view's ids,
// positions (exactly, as quantized), kind, team and flags; its velocities follow the published
// ones within the derivation's noise and lag; its positions lie within 1 cm of the simulator's
// float positions. Headings follow the derived velocities (or are corrected beyond 45°) and are
// not compared here. The server side has the same idea in net_server_raw_client.hpp.

#include <algorithm>
#include <cmath>
#include <string>

#include "net_loopback_harness.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::test {

// Largest per-axis gap between a derived and a published velocity that still counts as the
// same world. The derivation filters 1 cm position steps (0.3 m/s over one 30 Hz snapshot) with
// gain 1/2 and lags turning agents; a velocity sign-flipped or zeroed on a walking agent
// (1.2-1.6 m/s) is mostly beyond it, and the RMS bound below catches what is not.
inline constexpr float kMaxVelocityErrorPerAxis = 1.5f;
// RMS over all agents and both axes: about 0.1 m/s on the yard (0.11 against the simulation on
// the plaza, SPEC.md §5.1); a view with every velocity zeroed is 0.5-0.7 m/s off.
inline constexpr float kMaxVelocityErrorRms = 0.3f;
inline constexpr float kMaxPositionError = 0.01f;  // m, against the simulator's floats

struct VelocityError {
  float max_per_axis = 0;  // m/s
  float rms = 0;           // m/s, over agents and axes
};

// "" when `view` matches the world the server published at its tick (see above), else what
// differs. `velocity`, if given, receives the velocity error against the published view.
inline std::string differs_from_world(const SimServer& server, const protocol::View& view,
                                      VelocityError* velocity = nullptr) {
  const std::string at = " at tick " + std::to_string(view.tick);
  const auto published = server.view_at(view.tick);
  if (!published) return "the server has no record of tick " + std::to_string(view.tick);
  const auto& want = published->agents;
  if (view.agents.size() != want.size()) {
    return std::to_string(view.agents.size()) + " agents, the server published " +
           std::to_string(want.size()) + at;
  }
  VelocityError ve;
  double sum_sq = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    const auto& a = view.agents[i];
    const auto& b = want[i];
    if (a.id != b.id || a.x != b.x || a.y != b.y || a.kind != b.kind || a.team != b.team ||
        a.flags != b.flags) {
      return "agent " + std::to_string(b.id) + " differs (id, position, kind, team or flags)" + at;
    }
    const float dx = std::abs(protocol::Quantization::vx_of(a) - protocol::Quantization::vx_of(b));
    const float dy = std::abs(protocol::Quantization::vy_of(a) - protocol::Quantization::vy_of(b));
    ve.max_per_axis = std::max({ve.max_per_axis, dx, dy});
    sum_sq += static_cast<double>(dx) * dx + static_cast<double>(dy) * dy;
  }
  if (!want.empty()) {
    ve.rms = static_cast<float>(std::sqrt(sum_sq / (2.0 * static_cast<double>(want.size()))));
  }
  if (velocity) *velocity = ve;
  if (ve.max_per_axis > kMaxVelocityErrorPerAxis) {
    return "a velocity is " + std::to_string(ve.max_per_axis) + " m/s off the published one" + at;
  }
  if (ve.rms > kMaxVelocityErrorRms) {
    return "velocities are " + std::to_string(ve.rms) + " m/s RMS off the published ones" + at;
  }
  const auto truth = server.truth_at(view.tick);
  if (truth.size() != view.agents.size()) {
    return std::to_string(view.agents.size()) + " agents, the simulator had " +
           std::to_string(truth.size()) + at;
  }
  const auto& q = server.quantization();
  float worst = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (view.agents[i].id != truth[i].id) {
      return "agent " + std::to_string(view.agents[i].id) + " is not the simulator's" + at;
    }
    worst = std::max({worst, std::abs(q.x_of(view.agents[i]) - truth[i].x),
                      std::abs(q.y_of(view.agents[i]) - truth[i].y)});
  }
  if (worst > kMaxPositionError) {
    return "max position error " + std::to_string(worst) + " m against the simulator" + at;
  }
  return {};
}

}  // namespace throng::test
