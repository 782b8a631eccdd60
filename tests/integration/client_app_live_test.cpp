// throng-client --server against an in-process server on loopback (the yard, 200 agents),
// headless for a few seconds: frames rendered (PNG at its own size, a non-empty video), and
// the saved snapshot is the server's world: the same agents by id, each within a tolerance of
// the server's position at a snapshot tick near the file's.

#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/videoio.hpp>

#include "client_app_support.hpp"

namespace {

using namespace throng;
using namespace std::chrono_literals;
using test::ClientAppDir;
using test::SimServer;

TEST(ClientAppLive, RendersTheServersWorldAndSavesIt) {
  std::string error;
  SimServer::Options so;
  so.agents = 200;
  auto server = SimServer::start(so, error);
  ASSERT_TRUE(server) << error;
  ClientAppDir dir;
  const std::vector<std::string> args{"--server",   "127.0.0.1:" + std::to_string(server->port()),
                                      "--headless", "--seconds",
                                      "3",          "--fps",
                                      "15",         "--width",
                                      "320",        "--height",
                                      "180",        "--png",
                                      "live.png",   "--png-width",
                                      "400",        "--png-height",
                                      "240",        "--video",
                                      "live.mp4",   "--save-snapshot",
                                      "live.json",  "--role",
                                      "player",     "--trails"};
  auto client = test::start_client(args, dir);
  const auto r = client->wait(60s);
  ASSERT_TRUE(r.exited) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("connection: streaming"), std::string::npos) << r.output;
  // Fitted to the whole floor: no viewport, the server's shared view (all 200 agents).
  EXPECT_EQ(r.output.find("viewport: sending"), std::string::npos) << r.output;

  const auto img = test::read_png(dir.file("live.png"));
  ASSERT_FALSE(img.empty()) << r.output;
  EXPECT_EQ(img.cols, 400);  // drawn again at --png-width x --png-height
  EXPECT_EQ(img.rows, 240);
  ASSERT_TRUE(std::filesystem::exists(dir.file("live.mp4"))) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir.file("live.mp4")), 1000u);
  // 3 s at 15 fps: 45 frames in the video, however many the machine rendered.
  EXPECT_NE(r.output.find("video 45 frames"), std::string::npos) << r.output;
  cv::VideoCapture video(dir.file("live.mp4"));
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  for (cv::Mat f; video.read(f); ++frames) {
    ASSERT_EQ(f.cols, 320);
    ASSERT_EQ(f.rows, 180);
  }
  EXPECT_EQ(frames, 45);  // it plays back, every slot there

  const auto saved = render::read_snapshot_file(dir.file("live.json"));
  EXPECT_EQ(saved.plan.name, "yard");
  EXPECT_FLOAT_EQ(saved.plan.max_x, 30);
  EXPECT_FLOAT_EQ(saved.plan.max_y, 20);
  // The player's own leader joins the 200 (a remote agent), so compare with the server's count.
  EXPECT_GE(saved.agents.size(), 200u);
  // Agents walk about 1.3 m/s; 0.35 m is a quarter of a second of walking, while the
  // interpolation is far closer than that to some snapshot tick.
  EXPECT_EQ(test::differs_from_server(saved, *server, 0.35f), "");
  bool own_leader = false;
  for (const auto& a : saved.agents) own_leader |= (a.mark & render::kMarkOwnLeader) != 0;
  EXPECT_TRUE(own_leader) << "the player's leader is marked";
}

}  // namespace

namespace {

TEST(ClientAppLive, AFollowingPlayerSendsItsViewport) {
  // Following zooms in on the own leader: the view no longer shows the whole floor, so the
  // client starts sending it as its viewport (a fitted view sends none, see the test above).
  std::string error;
  auto server = throng::test::SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  throng::test::ClientAppDir dir;
  const std::vector<std::string> args{"--server",   "127.0.0.1:" + std::to_string(server->port()),
                                      "--headless", "--seconds",
                                      "2",          "--fps",
                                      "10",         "--width",
                                      "160",        "--height",
                                      "90",         "--role",
                                      "player",     "--follow"};
  const auto r = throng::test::start_client(args, dir)->wait(std::chrono::seconds(60));
  ASSERT_TRUE(r.exited) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("viewport: sending"), std::string::npos) << r.output;
}

}  // namespace
