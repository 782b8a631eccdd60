// Each force term against values computed by hand from the published formulas
// (Helbing 2000 eq. 2-3, Moussaid 2010 eq. 4-6, the seed's fix of section 3.2).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fast_math.hpp"
#include "forces.hpp"

using namespace throng::sim;

namespace {
ForceParams published() {
  return ForceParams{};
}  // A=2000, B=0.08, k=1.2e5, kappa=2.4e5
}  // namespace

TEST(FastMath, ExpMatchesLibmWithin3e7Relative) {
  for (float x = -80.0f; x <= 80.0f; x += 0.01337f) {
    const double ref = std::exp(static_cast<double>(x));
    EXPECT_NEAR(exp_approx(x) / ref, 1.0, 3e-7) << "x=" << x;
  }
  EXPECT_FLOAT_EQ(exp_approx(0.0f), 1.0f);
  EXPECT_GT(exp_approx(-1000.0f), 0.0f);            // clamped, not 0 or NaN
  EXPECT_TRUE(std::isfinite(exp_approx(1000.0f)));  // clamped, not inf
}

TEST(AgentAgentForce, SocialRepulsionOutOfContactIsotropicWeight) {
  ForceParams p = published();
  p.sliding_fix = false;
  // i at (1,0), j at (0,0): d = 1, r_ij = 0.6, standing (e = 0): w = lambda + (1-lambda)/2.
  const Force2 f = agent_agent_force(p, 1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0.0f, 0.0f, 0.0f, 0.0f);
  const double expected = 2000.0 * std::exp(-0.4 / 0.08) * 0.75;  // 10.1069 N
  EXPECT_NEAR(f.x, expected, 1e-3);
  EXPECT_NEAR(f.y, 0.0, 1e-6);
}

TEST(AgentAgentForce, AnisotropyWeighsWhoIsInFront) {
  ForceParams p = published();
  p.sliding_fix = false;
  // i at (1,0) looking at j (e = (-1,0)): cos phi = 1, w = 1.
  const Force2 front = agent_agent_force(p, 1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0, 0, -1.0f, 0.0f);
  // i looking away (e = (1,0)): cos phi = -1, w = lambda = 0.5.
  const Force2 behind = agent_agent_force(p, 1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0, 0, 1.0f, 0.0f);
  EXPECT_NEAR(front.x, 2000.0 * std::exp(-5.0), 1e-3);         // 13.4759 N
  EXPECT_NEAR(behind.x, 0.5 * 2000.0 * std::exp(-5.0), 1e-3);  // 6.7379 N
}

TEST(AgentAgentForce, BodyAndSlidingForceInContact) {
  ForceParams p = published();
  p.sliding_fix = false;
  // d = 0.5, r_ij = 0.6: overlap 0.1 m. n = (1,0), t = (0,1). v_j - v_i = (0,1): dv^t = 1.
  const Force2 f = agent_agent_force(p, 0.5f, 0.0f, 0.5f, 2.0f, 0.6f, 0.0f, 1.0f, 0.0f, 0.0f);
  const double social = 2000.0 * std::exp(0.1 / 0.08) * 0.75;  // 5235.5 N
  const double body = 1.2e5 * 0.1;                             // 12000 N
  const double sliding = 2.4e5 * 0.1 * 1.0;                    // 24000 N
  EXPECT_NEAR(f.x, social + body, 0.05);
  EXPECT_NEAR(f.y, sliding, 0.05);
}

TEST(AgentAgentForce, SlidingFixPushesEachAgentToItsRight) {
  ForceParams p = published();
  p.sliding_fix = true;
  // i at (0,0) heading +x towards j at (1,0), equal velocities (dv = 0 <= epsilon):
  // n_ij = (-1,0), t_ij = (0,-1); upsilon_i = 0.15 * (e_y, -e_x) = (0,-0.15); dv^t = 0.15.
  // g_slide = B exp((0.6 - 1)/B) = 0.08 e^-5; tangential = kappa g_slide dv^t along t.
  const Force2 f = agent_agent_force(p, -1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0, 0, 1.0f, 0.0f);
  const double tangential = 2.4e5 * 0.08 * std::exp(-5.0) * 0.15;  // 19.40 N
  EXPECT_NEAR(f.x, -2000.0 * std::exp(-5.0), 1e-3);                // pushed back along n (w = 1)
  EXPECT_NEAR(f.y, -tangential, 1e-3);                             // and to its right (-y)

  // j, mirrored (heading -x): pushed to its own right (+y): the pair separates sideways.
  const Force2 fj = agent_agent_force(p, 1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0, 0, -1.0f, 0.0f);
  EXPECT_NEAR(fj.y, tangential, 1e-3);

  // Without the fix (Helbing 2000), no tangential force at all out of contact.
  p.sliding_fix = false;
  const Force2 off = agent_agent_force(p, -1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0, 0, 1.0f, 0.0f);
  EXPECT_EQ(off.y, 0.0f);
}

TEST(AgentAgentForce, FixActsOnApproachWhenTheTangentialDifferenceVanishes) {
  ForceParams p = published();
  // Head-on at 1.3 m/s each: |dv| = 2.6 but dv^t = 0, the case the seed describes.
  const Force2 moving = agent_agent_force(p, -1.0f, 0.0f, 1.0f, 1.0f, 0.6f, -2.6f, 0, 1.0f, 0.0f);
  EXPECT_LT(moving.y, -1.0f);  // already sidestepping to its right
  // Testing the whole difference instead, the fix waits until both have stopped.
  p.fix_on_tangential = false;
  const Force2 whole = agent_agent_force(p, -1.0f, 0.0f, 1.0f, 1.0f, 0.6f, -2.6f, 0, 1.0f, 0.0f);
  EXPECT_EQ(whole.y, 0.0f);
  const Force2 stopped = agent_agent_force(p, -1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0.0f, 0, 1.0f, 0.0f);
  EXPECT_LT(stopped.y, -1.0f);
}

TEST(AgentAgentForce, FixIsInactiveAboveEpsilon) {
  ForceParams p = published();
  // A tangential difference of 1 m/s > epsilon: Helbing's own term, zero out of contact.
  const Force2 f = agent_agent_force(p, -1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 0.0f, 1.0f, 1.0f, 0.0f);
  EXPECT_EQ(f.y, 0.0f);
}

TEST(WallForce, RepulsionAndFriction) {
  const ForceParams p = published();
  // Agent of radius 0.3 at 0.5 m from the wall, n = (0,1).
  const Force2 far = wall_force(p, 0.0f, 0.5f, 0.5f, 0.3f, 1.0f, 0.0f);
  EXPECT_NEAR(far.y, 2000.0 * std::exp(-0.2 / 0.08), 1e-2);  // 164.17 N
  EXPECT_NEAR(far.x, 0.0, 1e-6);                             // no contact, no friction
  // In contact (d = 0.25, overlap 0.05), sliding along the wall at 1 m/s: t = (-1,0),
  // v.t = -1, friction = -kappa g (v.t) t = kappa * 0.05 * (-1,0) = opposes the motion.
  const Force2 touch = wall_force(p, 0.0f, 0.25f, 0.25f, 0.3f, 1.0f, 0.0f);
  EXPECT_NEAR(touch.y, 2000.0 * std::exp(0.05 / 0.08) + 1.2e5 * 0.05, 0.05);  // 9736.1 N
  EXPECT_NEAR(touch.x, -2.4e5 * 0.05, 0.05);                                  // -12000 N
}

TEST(DrivingForce, RelaxesTowardsDesiredVelocity) {
  const ForceParams p = published();  // tau = 0.5 s
  const Force2 a = driving_accel(p, 1.3f, 1.0f, 0.0f, 0.3f, 0.4f);
  EXPECT_NEAR(a.x, 2.0, 1e-6);
  EXPECT_NEAR(a.y, -0.8, 1e-6);
}

TEST(GroupForce, GazeSlowsAnAgentAheadOfItsGroup) {
  const ForceParams p = published();  // beta1 = 4, vision +-90 degrees
  // Centre straight behind: alpha = 180 - 90 = 90 degrees.
  const Force2 behind = group_gaze_accel(p, 1.0f, 0.0f, -1.0f, 0.0f);
  EXPECT_NEAR(behind.x, -4.0 * std::numbers::pi / 2.0, 1e-4);
  EXPECT_NEAR(behind.y, 0.0, 1e-6);
  // Centre at 60 degrees: in view, no force.
  const Force2 seen = group_gaze_accel(p, 1.0f, 0.0f, 0.5f, 0.866f);
  EXPECT_EQ(seen.x, 0.0f);
  // Centre at 120 degrees: alpha = 30 degrees.
  const Force2 side = group_gaze_accel(p, 2.0f, 0.0f, -0.5f, 0.866f);
  EXPECT_NEAR(side.x, -4.0 * (std::numbers::pi / 6.0) * 2.0, 1e-3);
}

TEST(GroupForce, AttractionBeyondHalfGroupSize) {
  const ForceParams p = published();  // beta2 = 3
  // Three members: threshold (3 - 1)/2 = 1 m.
  const Force2 pull = group_attraction_accel(p, 0.0f, 2.0f, 3);
  EXPECT_NEAR(pull.y, 3.0, 1e-6);
  const Force2 none = group_attraction_accel(p, 0.0f, 0.9f, 3);
  EXPECT_EQ(none.y, 0.0f);
  // Two members: threshold 0.5 m.
  EXPECT_NEAR(group_attraction_accel(p, 0.6f, 0.0f, 2).x, 3.0, 1e-6);
}

TEST(GroupForce, RepulsionBetweenCloseMembers) {
  const ForceParams p = published();  // beta3 = 1, d0 = 0.6 m
  const Force2 rep = group_repulsion_accel(p, 0.3f, 0.4f);
  EXPECT_NEAR(rep.x, 0.6, 1e-6);
  EXPECT_NEAR(rep.y, 0.8, 1e-6);
  const Force2 none = group_repulsion_accel(p, 0.7f, 0.0f);
  EXPECT_EQ(none.x, 0.0f);
}
