// A fixed frame rendered headless: the colours at known agents and on the floor plan.

#include <gtest/gtest.h>

#include <numbers>

#include "render/render_support.hpp"

namespace throng::render::test {
namespace {

constexpr int kW = 1280, kH = 720;
// Heading north: the heading mark points up, away from the pixels probed beside a disc.
constexpr float kNorth = std::numbers::pi_v<float> / 2;
// test_plan()'s grid has lines every 5 m at the fitted scale (every 1 m zoomed in): agents
// and probes sit off them.

class RenderPixels : public ::testing::TestWithParam<int> {  // MSAA samples
protected:
  RenderPixels() : ctx_(kW, kH, GetParam()), plan_(test_plan()) {
    frame_.plan = &plan_;
    frame_.view = fit_view(plan_, kW, kH);
    frame_.hud.visible = false;
  }
  Image draw(std::vector<AgentInstance> agents) {
    agents_ = std::move(agents);  // the frame's span must outlive the draw
    frame_.agents = agents_;
    return render(ctx_, renderer_, frame_);
  }
  [[nodiscard]] Pixel px(float x, float y) const { return world_to_pixel(frame_.view, x, y); }

  HeadlessContext ctx_;
  Renderer renderer_;
  FloorPlan plan_;
  std::vector<AgentInstance> agents_;
  Frame frame_;
};

TEST_P(RenderPixels, AgentsHaveTheirKindsColours) {
  constexpr float pi = std::numbers::pi_v<float>;
  const std::vector<AgentInstance> agents = {
      agent(1, 11.3f, 16.3f, AgentKind::Virtual),
      agent(2, 14.7f, 16.3f, AgentKind::Tracked, 0, 0, 0, pi),  // heading west
      agent(3, 18.3f, 16.3f, AgentKind::Virtual, 1),            // team 1's ring
      agent(4, 22.6f, 16.3f, AgentKind::Tracked, 0, kAgentGhost),
      agent(5, 26.4f, 16.3f, AgentKind::Remote, 0, kAgentPlayer),
  };
  const Image img = draw(agents);
  const float r = disc_radius_px(frame_.view);
  ASSERT_GT(r, 5.0f);  // the fit gives ~22 px/m: discs big enough to probe inside

  EXPECT_COLOUR_NEAR(img.at(px(11.3f, 16.3f)), hex(palette::kVirtual), 4);
  EXPECT_COLOUR_NEAR(img.at(px(14.7f, 16.3f)), hex(palette::kTracked), 4);
  EXPECT_COLOUR_NEAR(img.at(px(18.3f, 16.3f)), hex(palette::kVirtual), 4);
  EXPECT_COLOUR_NEAR(img.at(px(26.4f, 16.3f)), hex(palette::kRemote), 4);

  // The heading mark: darker than the body towards the heading (west), not the other way.
  const Pixel tracked = px(14.7f, 16.3f);
  const Rgb8 mark = img.at(tracked.x - 0.6f * r, tracked.y);
  const Rgb8 body = img.at(tracked.x + 0.6f * r, tracked.y);
  EXPECT_COLOUR_NEAR(body, hex(palette::kTracked), 4);
  EXPECT_LT(mark.r, hex(palette::kTracked).r / 2);

  // Team ring: outside the body, in the team's colour (above the disc: away from the mark).
  const Pixel teamed = px(18.3f, 16.3f);
  const float ring = std::max(2.0f, 0.35f * r);
  EXPECT_COLOUR_NEAR(img.at(teamed.x, teamed.y - r - 0.5f * ring), hex(0xE69F00), 24);
  // ... and a disc with no team has none there: the floor.
  const Pixel plain = px(11.3f, 16.3f);
  EXPECT_COLOUR_NEAR(img.at(plain.x, plain.y - r - 0.5f * ring), hex(palette::kFloor), 6);

  // A ghost is neither the tracked red nor the floor, and still reads as red.
  const Rgb8 ghost = img.at(px(22.6f, 16.3f));
  EXPECT_GT(distance(ghost, hex(palette::kTracked)), 80);
  EXPECT_GT(distance(ghost, hex(palette::kFloor)), 20);
  EXPECT_GT(ghost.r, ghost.g + 20);

  // A remote player carries a marker outside its disc (dashed: some of the band is white).
  const Pixel remote = px(26.4f, 16.3f);
  int bright = 0;
  for (int deg = 0; deg < 360; deg += 5) {
    const float a = static_cast<float>(deg) * pi / 180;
    const float d = std::max(r + 2.5f, r * 1.72f + 1.0f);
    const Rgb8 c = img.at(remote.x + d * std::cos(a), remote.y + d * std::sin(a));
    if (distance(c, hex(palette::kMarker)) < 60) ++bright;
  }
  EXPECT_GT(bright, 10);
  EXPECT_LT(bright, 62);  // dashed, not a full ring

  // The floor away from agents, and the background outside the bounds.
  EXPECT_COLOUR_NEAR(img.at(px(30.5f, 11.5f)), hex(palette::kFloor), 2);
  EXPECT_COLOUR_NEAR(img.at(px(-2, 15)), hex(palette::kBackground), 2);
  EXPECT_COLOUR_NEAR(img.at(5, static_cast<float>(kH) - 5), hex(palette::kBackground), 2);
}

TEST_P(RenderPixels, OwnLeaderIsHighlighted) {
  const Image plain = draw({agent(1, 20, 15, AgentKind::Remote, 0, kAgentPlayer | kAgentLeader)});
  const Image own =
      draw({agent(1, 20, 15, AgentKind::Remote, 0, kAgentPlayer | kAgentLeader, kMarkOwnLeader)});
  // A solid yellow halo all round: probe the four sides just outside the (leader's) disc.
  const Pixel c = px(20, 15);
  const float r = disc_radius_px(frame_.view) * 1.15f;
  const float d = r + 3.2f;
  for (const auto& [dx, dy] : {std::pair{d, 0.0f}, {-d, 0.0f}, {0.0f, d}, {0.0f, -d}}) {
    EXPECT_COLOUR_NEAR(own.at(c.x + dx, c.y + dy), hex(palette::kOwnLeader), 40);
    EXPECT_GT(distance(plain.at(c.x + dx, c.y + dy), hex(palette::kOwnLeader)), 60);
  }
}

TEST_P(RenderPixels, PeopleAreDrawnOverTheCrowd) {
  // A tracked person listed first, a virtual agent on the same spot after it: the person
  // still shows (the crowd is drawn first, whatever the order of the array).
  const Image img = draw({agent(1, 20.5f, 12.5f, AgentKind::Tracked, 0, 0, 0, kNorth),
                          agent(2, 20.5f, 12.5f, AgentKind::Virtual, 0, 0, 0, kNorth)});
  EXPECT_COLOUR_NEAR(img.at(px(20.5f, 12.5f)), hex(palette::kTracked), 4);
}

TEST_P(RenderPixels, FloorPlanWallsAndZones) {
  const Image img = draw({});
  EXPECT_COLOUR_NEAR(img.at(px(10, 25)), hex(palette::kWall), 6);
  // Inside the pen: the floor tinted with the capture colour (not the bare floor).
  const Rgb8 pen = img.at(px(3.5f, 4));
  EXPECT_GT(distance(pen, hex(palette::kFloor)), 8);
  EXPECT_GT(pen.g, hex(palette::kFloor).g);
  // The pen's outline.
  EXPECT_COLOUR_NEAR(img.at(px(6, 5).x - 1, px(6, 5).y), hex(palette::kZoneCapture), 40);
  // The bounds' outline just outside the floor.
  const Pixel corner = px(20, 0);
  EXPECT_COLOUR_NEAR(img.at(corner.x, corner.y + 1), hex(palette::kBounds), 30);
  // No plan: background everywhere.
  frame_.plan = nullptr;
  const Image none = draw({});
  EXPECT_COLOUR_NEAR(none.at(px(20, 15)), hex(palette::kBackground), 2);
}

TEST_P(RenderPixels, DiscAtTheEdgeIsNotClipped) {
  // The centre 2 px left of the framebuffer: its right part must still show.
  const Pixel world = pixel_to_world(frame_.view, -2.0f, 360.5f);
  const Image img = draw({agent(1, world.x, world.y, AgentKind::Tracked, 0, 0, 0, kNorth)});
  EXPECT_COLOUR_NEAR(img.at(2, 360), hex(palette::kTracked), 8);
}

TEST_P(RenderPixels, ZoomedInDiscsStayDiscs) {
  // Past the point-size limit the discs are drawn as instanced quads: same look.
  frame_.view.px_per_m = 400;
  frame_.view.center_x = 20;
  frame_.view.center_y = 15;
  const Image img =
      draw({agent(1, 20.5f, 15.5f, AgentKind::Tracked, 1, 0, 0, std::numbers::pi_v<float>)});
  const float r = disc_radius_px(frame_.view);
  const Pixel c = px(20.5f, 15.5f);
  EXPECT_COLOUR_NEAR(img.at(c.x + 0.9f * r, c.y), hex(palette::kTracked), 6);
  EXPECT_COLOUR_NEAR(img.at(c.x, c.y + 0.9f * r), hex(palette::kTracked), 6);
  EXPECT_COLOUR_NEAR(img.at(c.x + 1.1f * r, c.y), hex(0xE69F00), 6);
  EXPECT_COLOUR_NEAR(img.at(c.x + 1.5f * r, c.y), hex(palette::kFloor), 2);
}

TEST_P(RenderPixels, TrailsFollowTrackedPeopleOnly) {
  frame_.trails = true;
  // A tracked person and a virtual agent walk east 4 m over a second.
  for (int i = 0; i <= 30; ++i) {
    frame_.time_s = i / 30.0;
    const float x = 10 + 4.0f * static_cast<float>(i) / 30;
    draw({agent(1, x, 11.3f, AgentKind::Tracked), agent(2, x, 21.3f, AgentKind::Virtual)});
  }
  const Image img = render(ctx_, renderer_, frame_);
  // Behind the person: reddish; behind the virtual agent: floor.
  const Rgb8 trail = img.at(px(12.3f, 11.3f));
  EXPECT_GT(trail.r, hex(palette::kFloor).r + 40);
  EXPECT_COLOUR_NEAR(img.at(px(12.3f, 21.3f)), hex(palette::kFloor), 2);
  // Trails off: gone.
  frame_.trails = false;
  const Image off = render(ctx_, renderer_, frame_);
  EXPECT_COLOUR_NEAR(off.at(px(12.3f, 11.3f)), hex(palette::kFloor), 2);
}

TEST_P(RenderPixels, HundredThousandAgentsAreDrawn) {
  std::vector<AgentInstance> agents;
  for (uint32_t i = 0; i < 100'000; ++i)
    agents.push_back(agent(i, 0.5f + static_cast<float>(i % 400) * 0.1f,
                           0.5f + static_cast<float>(i / 400) * 0.1f, AgentKind::Virtual));
  agents.back().kind = static_cast<uint8_t>(AgentKind::Tracked);
  const AgentInstance last = agents.back();
  const Image img = draw(std::move(agents));
  // Covered by the crowd: grey wherever no heading mark happens to be.
  int grey = 0;
  for (float x = 15; x < 25; x += 1.03f)
    if (distance(img.at(px(x, 10)), hex(palette::kVirtual)) < 10) ++grey;
  EXPECT_GE(grey, 6);
  EXPECT_COLOUR_NEAR(img.at(px(last.x, last.y)), hex(palette::kTracked), 40);
}

INSTANTIATE_TEST_SUITE_P(Msaa, RenderPixels, ::testing::Values(0, 4),
                         [](const auto& p) { return "samples" + std::to_string(p.param); });

TEST(HeadlessContext, ReportsItsRendererAndRefusesBadSizes) {
  HeadlessContext ctx(64, 32, 0);
  EXPECT_FALSE(ctx.gl_renderer().empty());
  EXPECT_EQ(ctx.width(), 64);
  EXPECT_EQ(ctx.height(), 32);
  std::vector<uint8_t> rgb;
  ctx.read_rgb(rgb);
  EXPECT_EQ(rgb.size(), 64u * 32u * 3u);
  EXPECT_THROW(ctx.resize(0, 10), RenderError);
  EXPECT_THROW(HeadlessContext(100000, 10), RenderError);
  EXPECT_THROW(HeadlessContext(10, 10, -1), RenderError);
  // Two contexts at once share the display; each keeps drawing after the other goes.
  {
    HeadlessContext other(16, 16, 4);
    Renderer r;
    other.bind();
    Frame f;
    f.view.width = 16;
    f.view.height = 16;
    r.draw(f);
  }
  ctx.bind();
  Renderer r;
  Frame f;
  f.view.width = 64;
  f.view.height = 32;
  r.draw(f);
  ctx.read_rgb(rgb);
  EXPECT_COLOUR_NEAR((Rgb8{rgb[0], rgb[1], rgb[2]}), hex(palette::kBackground), 2);
}

TEST(HeadlessContext, ReadsTopRowFirst) {
  HeadlessContext ctx(40, 30, 0);
  FloorPlan plan;
  plan.max_x = 40;
  plan.max_y = 30;
  Renderer r;
  Frame f;
  f.plan = &plan;
  f.view = fit_view(plan, 40, 30, 0.0f);
  f.hud.visible = false;
  // One agent near the top-left (north-west) corner.
  const std::vector<AgentInstance> agents = {agent(1, 3, 27, AgentKind::Tracked, 0, 0, 0, kNorth)};
  f.agents = agents;
  const Image img = render(ctx, r, f);
  EXPECT_COLOUR_NEAR(img.at(3, 3), hex(palette::kTracked), 60);
  EXPECT_COLOUR_NEAR(img.at(3, 26), hex(palette::kFloor), 4);
}

}  // namespace
}  // namespace throng::render::test
