#pragma once
// The force terms of the group social-force model as small pure functions, shared by the
// world's kernel and the unit tests. Forces are in newtons unless a name says accel (m/s^2).
// Branch-free (selects, no early returns) so that the kernel's loop over neighbours
// vectorises. Sources: see throng/sim/params.hpp.

#include <cmath>

#include "fast_math.hpp"
#include "throng/sim/params.hpp"

namespace throng::sim {

struct Force2 {
  float x = 0.0f;
  float y = 0.0f;
};

// Loop-invariant constants of the agent-agent force, unpacked from ForceParams so the
// vectorised kernel reads only plain floats.
struct PairConsts {
  float A, B, inv_B, k, kappa, lambda, eps2, upsilon;
  bool fix, fix_tangential;
  explicit PairConsts(const ForceParams& p)
      : A(p.A),
        B(p.B),
        inv_B(1.0f / p.B),
        k(p.k),
        kappa(p.kappa),
        lambda(p.anisotropy),
        eps2(p.fix_epsilon * p.fix_epsilon),
        upsilon(p.fix_upsilon),
        fix(p.sliding_fix),
        fix_tangential(p.fix_on_tangential) {}
};

// Force on agent i from agent j [H2000 eq. 2], with the anisotropy of [HJ2007] on the social
// term and the seed's fix of the tangential velocity difference [R2014 sec. 3.2].
//   dx, dy    p_i - p_j (m); d its length, inv_d = 1/d
//   rij       r_i + r_j (m)
//   dvx, dvy  v_j - v_i (m/s)
//   ex, ey    i's desired direction (unit, or zero when standing)
// n_ij = (p_i - p_j)/d points from j to i, t_ij = (-n_y, n_x).
inline Force2 agent_agent_force(const PairConsts& p, float dx, float dy, float d, float inv_d,
                                float rij, float dvx, float dvy, float ex, float ey) {
  const float nx = dx * inv_d, ny = dy * inv_d;
  const float tx = -ny, ty = nx;
  const float overlap = rij - d;
  // Capped at e^40: a deep overlap with a small B must stay a finite (huge) push, which the
  // acceleration cap then scales, not inf, which would zero it.
  const float xb = overlap * p.inv_B;
  const float e = exp_approx(xb < 40.0f ? xb : 40.0f);
  // w(phi) = lambda + (1 - lambda)(1 + cos phi)/2, cos phi = e_i . (-n_ij): full weight for
  // who is in front, lambda for who is behind.
  const float cos_phi = -(ex * nx + ey * ny);
  const float w = p.lambda + (1.0f - p.lambda) * 0.5f * (1.0f + cos_phi);
  const float g = overlap > 0.0f ? overlap : 0.0f;  // g(x) = x in contact, else 0
  const float normal = p.A * e * w + p.k * g;

  // The fix: a vanishing velocity difference is replaced by upsilon, here |upsilon| times i's
  // right-hand side (ey, -ex). Which difference: the tangential one |Delta v^t_ji| (the case
  // the seed describes, agents facing each other) or, with fix_on_tangential off, the whole
  // |Delta v_ji| (agents already at rest). A lock happens short of contact, where Helbing's
  // g() is zero, so the fixed term reaches as far as the social term:
  // g_slide = max(g, B exp(min(overlap, 0)/B)). See docs/simulation.md.
  // Written as arithmetic on 0/1 factors rather than branches or selects, so that GCC
  // vectorises the neighbour loop instead of predicating it.
  const float dvt_orig = dvx * tx + dvy * ty;  // Delta v^t_ji = (v_j - v_i) . t_ij
  const float ft = p.fix_tangential ? 1.0f : 0.0f;
  const float small = ft * (dvt_orig * dvt_orig) + (1.0f - ft) * (dvx * dvx + dvy * dvy);
  const float fm = static_cast<float>(p.fix & (small <= p.eps2));
  const float ux = p.upsilon * ey, uy = -p.upsilon * ex;
  const float ext = p.B * (e < 1.0f ? e : 1.0f);  // B exp(min(overlap, 0)/B)
  const float dvt = dvt_orig + fm * ((ux * tx + uy * ty) - dvt_orig);
  const float g_slide = g + fm * ((g > ext ? g : ext) - g);
  const float tangential = p.kappa * g_slide * dvt;
  return {normal * nx + tangential * tx, normal * ny + tangential * ty};
}

inline Force2 agent_agent_force(const ForceParams& p, float dx, float dy, float d, float inv_d,
                                float rij, float dvx, float dvy, float ex, float ey) {
  return agent_agent_force(PairConsts(p), dx, dy, d, inv_d, rij, dvx, dvy, ex, ey);
}

// Force on agent i from a wall whose closest point is q [H2000 eq. 3].
//   dx, dy  p_i - q; d its length (> 0); r_i the body radius; vx, vy the velocity of i.
inline Force2 wall_force(const ForceParams& p, float dx, float dy, float d, float r_i, float vx,
                         float vy) {
  const float inv_d = 1.0f / d;
  const float nx = dx * inv_d, ny = dy * inv_d;
  const float tx = -ny, ty = nx;
  const float overlap = r_i - d;
  const float g = overlap > 0.0f ? overlap : 0.0f;
  const float normal = p.A * exp_approx(overlap / p.B) + p.k * g;
  const float tangential = -p.kappa * g * (vx * tx + vy * ty);
  return {normal * nx + tangential * tx, normal * ny + tangential * ty};
}

// Driving acceleration (v0 e - v)/tau [H2000 eq. 1].
inline Force2 driving_accel(const ForceParams& p, float v0, float ex, float ey, float vx,
                            float vy) {
  return {(v0 * ex - vx) / p.tau, (v0 * ey - vy) / p.tau};
}

// Gaze term of the group force [M2010 eq. 4]: -beta1 alpha v, where alpha is how far (rad)
// the head must turn beyond the vision field to see the group's centre (cx, cy relative to
// p_i); zero when the centre is already in view or the agent is not moving.
inline Force2 group_gaze_accel(const ForceParams& p, float vx, float vy, float cx, float cy) {
  const float speed2 = vx * vx + vy * vy;
  const float c2 = cx * cx + cy * cy;
  if (speed2 < 1e-8f || c2 < 1e-8f) return {};
  const float cos_a = (vx * cx + vy * cy) / std::sqrt(speed2 * c2);
  const float angle = std::acos(cos_a < -1.0f ? -1.0f : (cos_a > 1.0f ? 1.0f : cos_a));
  const float alpha = angle > p.vision_half_angle ? angle - p.vision_half_angle : 0.0f;
  return {-p.beta1 * alpha * vx, -p.beta1 * alpha * vy};
}

// Attraction to the group's centre of mass [M2010 eq. 5]: beta2 U_i when the centre is
// farther than (N - 1)/2 m; (cx, cy) = centre - p_i.
inline Force2 group_attraction_accel(const ForceParams& p, float cx, float cy, unsigned n) {
  const float d = std::sqrt(cx * cx + cy * cy);
  const float threshold = 0.5f * static_cast<float>(n - 1);
  if (n < 2 || d <= threshold || d < 1e-6f) return {};
  return {p.beta2 * cx / d, p.beta2 * cy / d};
}

// Repulsion from another member k [M2010 eq. 6]: beta3 W_ik when closer than group_d0;
// (dx, dy) = p_i - p_k.
inline Force2 group_repulsion_accel(const ForceParams& p, float dx, float dy) {
  const float d2 = dx * dx + dy * dy;
  if (d2 >= p.group_d0 * p.group_d0 || d2 < 1e-12f) return {};
  const float d = std::sqrt(d2);
  return {p.beta3 * dx / d, p.beta3 * dy / d};
}

}  // namespace throng::sim
