// throng-client --snapshot FILE --headless --png OUT: a snapshot written here is rendered with
// no network; the PNG has the asked size, red where the tracked person stands, not red where
// the crowd and the empty floor are. A bad snapshot file or output path is a clear error with
// its own exit code, never a crash.

#include <gtest/gtest.h>

#include <fstream>

#include "client_app_support.hpp"
#include "throng/render/camera.hpp"

namespace {

using namespace throng;
using test::ClientAppDir;
using test::run_client;

constexpr int kBadSnapshot = 4, kOutput = 5, kBadOptions = 2;

render::SnapshotFile yard_snapshot() {
  render::SnapshotFile s;
  s.plan.name = "yard";
  s.plan.max_x = 40;
  s.plan.max_y = 20;
  s.plan.walls = {{0, 0, 40, 0}};
  s.tick = 1234;
  s.mode = "installation";
  render::AgentInstance tracked;
  tracked.id = 1;
  tracked.x = 10;
  tracked.y = 10;
  tracked.kind = static_cast<uint8_t>(render::AgentKind::Tracked);
  tracked.flags = render::kAgentLeader;
  s.agents.push_back(tracked);
  for (uint32_t i = 0; i < 5; ++i) {
    render::AgentInstance v;
    v.id = 10 + i;
    v.x = 28 + 1.0f * static_cast<float>(i);
    v.y = 12;
    s.agents.push_back(v);
  }
  return s;
}

TEST(ClientAppSnapshot, RendersTheTrackedPersonRed) {
  ClientAppDir dir;
  const auto snap = yard_snapshot();
  render::write_snapshot_file(dir.file("s.json"), snap);
  const auto r = run_client({"--snapshot", "s.json", "--headless", "--png", "s.png", "--width",
                             "400", "--height", "240", "--no-hud"},
                            dir);
  ASSERT_TRUE(r.exited) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto img = test::read_png(dir.file("s.png"));
  ASSERT_FALSE(img.empty()) << r.output;
  EXPECT_EQ(img.cols, 400);
  EXPECT_EQ(img.rows, 240);
  // Where the client's camera puts things: fitted to the plan, like --snapshot does.
  const auto view = render::fit_view(snap.plan, 400, 240);
  const auto person = render::world_to_pixel(view, 10, 10);
  EXPECT_TRUE(
      test::any_near(img, static_cast<int>(person.x), static_cast<int>(person.y), 1, test::reddish))
      << "no red at the tracked person (" << person.x << ", " << person.y << ")";
  const auto crowd = render::world_to_pixel(view, 30, 12);
  EXPECT_FALSE(
      test::any_near(img, static_cast<int>(crowd.x), static_cast<int>(crowd.y), 2, test::reddish))
      << "the virtual crowd is not red";
  const auto floor = render::world_to_pixel(view, 20, 4);
  EXPECT_FALSE(
      test::reddish(test::pixel(img, static_cast<int>(floor.x), static_cast<int>(floor.y))));
  EXPECT_NE(r.output.find("tick 1234"), std::string::npos) << r.output;
}

TEST(ClientAppSnapshot, ABadSnapshotFileIsAClearError) {
  ClientAppDir dir;
  {
    std::ofstream bad(dir.file("bad.json"));
    bad << "{\"this\": \"is not a snapshot\"";
  }
  for (const char* file : {"bad.json", "missing.json"}) {
    const auto r = run_client({"--snapshot", file, "--headless", "--png", "x.png"}, dir);
    ASSERT_TRUE(r.exited) << file << ": " << r.output;  // no crash, no signal
    EXPECT_EQ(r.exit_code, kBadSnapshot) << file << ": " << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << r.output;  // names the file
    EXPECT_FALSE(std::filesystem::exists(dir.file("x.png")));
  }
}

TEST(ClientAppSnapshot, AnUnwritablePngAndABadCommandLine) {
  ClientAppDir dir;
  render::write_snapshot_file(dir.file("s.json"), yard_snapshot());
  auto r = run_client({"--snapshot", "s.json", "--headless", "--png", "no/such/dir/x.png",
                       "--width", "64", "--height", "64"},
                      dir);
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, kOutput) << r.output;
  r = run_client({"--snapshot", "s.json", "--headless"}, dir);  // no --png
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, kBadOptions) << r.output;
  EXPECT_NE(r.output.find("--png"), std::string::npos) << r.output;
}

}  // namespace
