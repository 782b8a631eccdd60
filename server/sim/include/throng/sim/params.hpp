#pragma once
// Tunables of the group social-force model. Values here are the published defaults; scenes
// override them (policy lives in content/scenes/*.json, mechanism in src/).
//
// Sources:
//  [H2000] Helbing, Farkas, Vicsek 2000, "Simulating dynamical features of escape panic",
//          Nature 407. Eq. 1-2 and its Methods: A, B, k, kappa, m, tau.
//  [M2010] Moussaid, Perozo, Garnier, Helbing, Theraulaz 2010, "The walking behaviour of
//          pedestrian social groups and its impact on crowd dynamics", PLoS ONE 5(4).
//  [R2014] Rivalcoba, De Gyves, Rudomin, Pelechano 2014, "Coupling camera-tracked humans with
//          a simulated virtual crowd", GRAPP (the seed paper), section 3.2, eq. 7-9.
//  [HJ2007] Helbing, Johansson 2007/2009, anisotropic social force (weight lambda).

#include <cstdint>

namespace throng::sim {

struct ForceParams {
  // Driving force (v0 e - v)/tau  [H2000 eq. 1]
  float tau = 0.5f;               // s, relaxation time
  float speed_cap_factor = 1.3f;  // |v| <= factor * v0 (issue: 1.3 v0)

  // Agent-agent and agent-wall force [H2000 eq. 2-3]
  float A = 2000.0f;        // N, social repulsion strength
  float B = 0.08f;          // m, social repulsion range
  float k = 1.2e5f;         // kg/s^2, body force
  float kappa = 2.4e5f;     // kg/(m s), sliding friction
  float mass = 80.0f;       // kg
  float anisotropy = 0.5f;  // lambda of [HJ2007]: weight of what is behind (1 = isotropic)
  float cutoff = 2.0f;      // m, neighbour and wall interaction radius; also the grid cell size

  // The seed's fix of the tangential velocity difference [R2014 sec. 3.2, Fig. 13-14]:
  // when the velocity difference is below epsilon, the sliding term uses a constant vector
  // upsilon instead. upsilon is expressed in each agent's own frame (to its right-hand side),
  // so two agents facing each other get opposite tangential pushes and pass. The test is on
  // the tangential difference |(v_j - v_i) . t_ij| (fix_on_tangential, the case the seed
  // describes) or on |v_j - v_i|; see docs/simulation.md for why the first is the default.
  bool sliding_fix = true;
  bool fix_on_tangential = true;
  float fix_epsilon = 0.1f;   // m/s
  float fix_upsilon = 0.15f;  // m/s, |upsilon|: larger evades sooner [R2014 Fig. 14]

  // Group force [M2010 eq. 3-5]; all three are accelerations (m/s^2 per unit)
  float beta1 = 4.0f;                    // gaze: f = -beta1 * alpha * v
  float beta2 = 3.0f;                    // attraction to the group's centre beyond (N-1)/2 m
  float beta3 = 1.0f;                    // repulsion between members closer than group_d0
  float group_d0 = 0.6f;                 // m
  float vision_half_angle = 1.5707964f;  // rad, +-90 degrees field of view [M2010]

  // Followers of a leader aim at the point the leader will reach in follow_lookahead, and
  // walk at the leader's speed plus (distance - follow_distance) per second: they keep up
  // with a fast leader (their effective v0 becomes max(v0, leader speed)) and stand around a
  // leader who stops.
  float follow_distance = 1.5f;   // m
  float follow_lookahead = 0.5f;  // s

  // Numerical guards (not from the papers): a bound on |f| keeps eq. 9 from jumping an
  // agent across a wall or a neighbour at extreme compression (4+ agents/m^2).
  float max_acceleration = 300.0f;  // m/s^2
};

struct SimParams {
  double dt = 1.0 / 60.0;          // s, fixed timestep
  uint64_t seed = 1;               // all randomness derives from this
  uint32_t reorder_interval = 16;  // ticks between reordering agent arrays by grid cell
  ForceParams force;
};

}  // namespace throng::sim
