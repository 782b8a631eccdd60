// Interpolator: render-time positions between samples, bounded extrapolation, removals, and the
// server → local clock offset.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "support/quantization.hpp"
#include "throng/client/interpolation.hpp"

namespace {

using throng::client::Interpolator;
using throng::client::RenderAgent;
using throng::protocol::AgentState;
using throng::protocol::Quantization;

Quantization plaza() {
  return throng::test::plaza_quantization();
}

// Position in metres, velocity in m/s; heading in steps.
AgentState agent(uint32_t id, float x, float y, float vx = 0, float vy = 0, uint16_t heading = 0) {
  AgentState a;
  a.id = id;
  a.x = static_cast<uint16_t>(std::lround(x * 100));
  a.y = static_cast<uint16_t>(std::lround(y * 100));
  a.vx = static_cast<int16_t>(std::lround(vx * throng::protocol::kVelocityStepsPerMps));
  a.vy = static_cast<int16_t>(std::lround(vy * throng::protocol::kVelocityStepsPerMps));
  a.heading = heading;
  return a;
}

std::vector<RenderAgent> render(const Interpolator& in, double local_now) {
  std::vector<RenderAgent> out;
  in.sample(local_now, out);
  return out;
}

constexpr double kDelay = 0.1;
constexpr double kMaxExtrapolation = 0.2;
constexpr double kOffset = 1000.0;  // local clock − server clock in these tests

TEST(ClientInterpolation, InterpolatesBetweenBracketingSamples) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  const AgentState a0 = agent(7, 1.0f, 2.0f, 1.0f, 0.0f);
  const AgentState a1 = agent(7, 2.0f, 4.0f, 3.0f, 0.0f);
  in.push(1.0, std::span(&a0, 1));
  in.push(1.1, std::span(&a1, 1));
  in.note_arrival(1.0, 1.0 + kOffset);
  in.note_arrival(1.1, 1.1 + kOffset);
  ASSERT_TRUE(in.has_offset());
  EXPECT_NEAR(in.offset_s(), kOffset, 1e-9);

  // Local now 1.175 + offset renders server time 1.075: three quarters of the way.
  const auto out = render(in, 1.175 + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 7u);
  EXPECT_NEAR(out[0].x, 1.75f, 1e-4);
  EXPECT_NEAR(out[0].y, 3.5f, 1e-4);
  EXPECT_NEAR(out[0].vx, 2.5f, 1e-3);

  // Exactly on a sample: that sample.
  const auto at0 = render(in, 1.1 + kOffset);
  ASSERT_EQ(at0.size(), 1u);
  EXPECT_NEAR(at0[0].x, 1.0f, 1e-4);
}

TEST(ClientInterpolation, OutOfOrderSamplesAreSortedAndOnlyFourKept) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  // Arrive as 3, 1, 2: rendering at 1.5 must blend 1 and 2, not 3.
  for (const int k : {3, 1, 2}) {
    const AgentState a = agent(1, static_cast<float>(k), 1.0f);
    in.push(static_cast<double>(k), std::span(&a, 1));
  }
  in.note_arrival(3.0, 3.0 + kOffset);
  auto out = render(in, 1.5 + kDelay + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 1.5f, 1e-4);

  // Two more (4, 5): sample 1 is dropped, so before 2 the oldest kept one is shown.
  for (const int k : {4, 5}) {
    const AgentState a = agent(1, static_cast<float>(k), 1.0f);
    in.push(static_cast<double>(k), std::span(&a, 1));
  }
  out = render(in, 1.5 + kDelay + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 2.0f, 1e-4);
}

TEST(ClientInterpolation, ExtrapolatesFromTheNewestSampleForABoundedTime) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  const AgentState a = agent(3, 10.0f, 10.0f, 1.0f, -0.5f);
  in.push(5.0, std::span(&a, 1));
  in.note_arrival(5.0, 5.0 + kOffset);

  // 50 ms past the newest sample: coast on its velocity.
  auto out = render(in, 5.05 + kDelay + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 10.05f, 1e-4);
  EXPECT_NEAR(out[0].y, 9.975f, 1e-4);

  // Two seconds late: no further than max_extrapolation.
  out = render(in, 7.0 + kDelay + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 10.0f + 1.0f * kMaxExtrapolation, 1e-4);
  EXPECT_NEAR(out[0].y, 10.0f - 0.5f * kMaxExtrapolation, 1e-4);
}

TEST(ClientInterpolation, ExtrapolationStaysInsideTheScene) {
  Interpolator in(plaza(), kDelay, 1.0);
  const AgentState a = agent(3, 39.9f, 0.1f, 2.0f, -2.0f);
  in.push(1.0, std::span(&a, 1));
  in.note_arrival(1.0, 1.0 + kOffset);
  const auto out = render(in, 2.0 + kDelay + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_LE(out[0].x, 40.0f);
  EXPECT_GE(out[0].y, 0.0f);
}

TEST(ClientInterpolation, RemovedAgentsVanish) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  const std::vector<AgentState> three = {agent(1, 1, 1), agent(2, 2, 2), agent(3, 3, 3)};
  in.push(1.0, three);
  EXPECT_EQ(in.size(), 3u);
  const std::vector<AgentState> still = {agent(1, 1.1f, 1), agent(3, 3.1f, 3)};
  const std::vector<uint32_t> gone = {2};
  in.push(1.1, still, gone);
  EXPECT_EQ(in.size(), 2u);
  const auto out = render(in, 1.1 + kOffset);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].id, 1u);
  EXPECT_EQ(out[1].id, 3u);
}

TEST(ClientInterpolation, AgentsNoPartMentionsAnyMoreAreDroppedAsStale) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  const AgentState lost = agent(9, 5, 5);
  in.push(1.0, std::span(&lost, 1));
  // Agent 1 keeps being updated for two seconds; agent 9 never again.
  for (int i = 1; i <= 20; ++i) {
    const AgentState a = agent(1, 1, 1);
    in.push(1.0 + 0.1 * i, std::span(&a, 1));
  }
  EXPECT_EQ(in.size(), 1u);
  const auto out = render(in, 3.0 + kOffset);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 1u);
}

TEST(ClientInterpolation, HeadingTakesTheShortArc) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  // 10 steps below a full turn, then 10 steps above zero: the midpoint is zero, not π.
  constexpr uint16_t kSteps = throng::protocol::kHeadingSteps;
  const AgentState a0 = agent(1, 1, 1, 0, 0, kSteps - 10);
  const AgentState a1 = agent(1, 1, 1, 0, 0, 10);
  in.push(1.0, std::span(&a0, 1));
  in.push(1.1, std::span(&a1, 1));
  in.note_arrival(1.1, 1.1 + kOffset);
  const auto out = render(in, 1.05 + kDelay + kOffset);
  ASSERT_EQ(out.size(), 1u);
  const float h = out[0].heading;
  const float to_zero = std::min(h, 2 * std::numbers::pi_v<float> - h);
  EXPECT_LT(to_zero, 1e-3f) << h;
}

TEST(ClientInterpolation, ClockOffsetIsTheLeastDelayedArrival) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(0.003, 0.040);
  constexpr double kMinDelay = 0.003;
  double server = 10.0;
  for (int i = 0; i < 200; ++i, server += 1.0 / 30) {
    const double delay = i == 57 ? kMinDelay : jitter(rng);
    in.note_arrival(server, server + kOffset + delay);
  }
  // The minimum filter lands near the least-delayed arrival, never below it, and well below
  // the mean delay (~21 ms); the slow upward relaxation moves it at most 10 ms/s.
  EXPECT_GE(in.offset_s(), kOffset + kMinDelay - 1e-9);
  EXPECT_LT(in.offset_s(), kOffset + 0.015);
  // Rendering uses it: local now maps to server time now − offset − delay.
  EXPECT_NEAR(in.render_time_s(server + kOffset), server - (in.offset_s() - kOffset) - kDelay,
              1e-9);
}

TEST(ClientInterpolation, ClockOffsetFollowsAServerThatJumpedBack) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  in.note_arrival(100.0, 100.0 + kOffset);
  // The server restarted at time 0: arrivals now look 100 s "late". The estimate starts over.
  in.note_arrival(0.5, 100.5 + kOffset);
  EXPECT_NEAR(in.offset_s(), kOffset + 100.0, 1e-9);
}

TEST(ClientInterpolation, WithoutAClockTheNewestStateIsShown) {
  Interpolator in(plaza(), kDelay, kMaxExtrapolation);
  const AgentState a0 = agent(1, 1, 1);
  const AgentState a1 = agent(1, 2, 1);
  in.push(1.0, std::span(&a0, 1));
  in.push(1.1, std::span(&a1, 1));
  EXPECT_FALSE(in.has_offset());
  const auto out = render(in, 12345.0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 2.0f, 1e-4);
  in.clear();
  EXPECT_EQ(in.size(), 0u);
  EXPECT_TRUE(render(in, 0).empty());
}

}  // namespace
