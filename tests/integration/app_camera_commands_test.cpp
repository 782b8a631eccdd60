// throng-server's answer to an operator's relearn-background, in process and on loopback: a
// real net::Server with an operator and a raw vision process connected, a local synthetic
// camera run by VisionLink, and camera_command() as the server's loop calls it. The local
// camera's runner really restarts its training (RunnerStats::relearns), a remote camera's
// session gets the command, unknown names are refused with the names there are.

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "camera_commands.hpp"
#include "integration/net_server_raw_client.hpp"
#include "support/scene_builder.hpp"
#include "throng/net/world_bridge.hpp"
#include "vision_runtime.hpp"

namespace throng::test {
namespace {

using protocol::OperatorCommand;
using protocol::OperatorOp;
using protocol::OperatorResult;
using protocol::Role;

constexpr const char* kOperatorSecret = "op";
constexpr const char* kVisionSecret = "eyes";
constexpr auto kRelearnWithin = 15s;  // a few frames of a 30 fps camera, on a loaded machine

sim::SceneDesc camera_scene(bool with_camera) {
  sim::SceneDesc s = walled_scene("camera commands", {{0, 0}, {20, 20}});
  // Real time: 30 frames a second, not as fast as two shared cores allow.
  if (with_camera) s.cameras.push_back({"synthetic:people=2,seed=1,realtime=1", "", "", "floor"});
  return s;
}

class CameraCommandsTest : public ::testing::Test {
protected:
  void start(bool with_camera) {
    const sim::SceneDesc scene = camera_scene(with_camera);
    auto link = app::VisionLink::start(scene, app::VisionOptions{});
    ASSERT_TRUE(link.ok()) << link.error().message;
    link_ = std::move(*link);
    ASSERT_EQ(link_ != nullptr, with_camera);
    net::ServerConfig config;
    config.port = 0;
    config.operator_secret = kOperatorSecret;
    config.vision_secret = kVisionSecret;
    auto server =
        net::Server::start(config, net::describe_scene(scene), net::quantization_for(scene));
    ASSERT_TRUE(server.ok()) << server.error().message;
    server_ = std::move(*server);
    op_ = std::make_unique<RawClient>(server_->port(), net::quantization_for(scene));
    ASSERT_TRUE(op_->hello(Role::Operator, kOperatorSecret).welcome);
  }

  // What the server's loop does with each command it takes.
  void pump() {
    for (net::Command& c : server_->take_commands()) {
      if (const auto* op = std::get_if<net::OperatorRequest>(&c)) {
        if (auto r = app::camera_command(*op, link_.get(), server_.get()))
          server_->send_operator_result(op->session, *r);
      }
    }
  }

  std::optional<OperatorResult> relearn(const std::string& camera) {
    const OperatorCommand c{++request_, OperatorOp::RelearnBackground, 0, 0, 0, camera};
    EXPECT_TRUE(op_->tcp.send(c));
    const auto until = Clock::now() + 5s;
    while (Clock::now() < until) {
      pump();
      if (auto r = op_->tcp.wait_for<OperatorResult>(10ms)) {
        EXPECT_EQ(r->request_id, request_);
        return r;
      }
    }
    return std::nullopt;
  }

  uint64_t relearns() const { return link_->cameras().at(0).stats.relearns; }

  bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds within) {
    const auto until = Clock::now() + within;
    while (Clock::now() < until) {
      pump();
      if (done()) return true;
      std::this_thread::sleep_for(10ms);
    }
    return done();
  }

  std::unique_ptr<app::VisionLink> link_;
  std::unique_ptr<net::Server> server_;
  std::unique_ptr<RawClient> op_;
  uint32_t request_ = 0;
};

TEST_F(CameraCommandsTest, TheServersOwnCameraRelearnsItsBackground) {
  ASSERT_NO_FATAL_FAILURE(start(true));
  ASSERT_EQ(link_->cameras().at(0).name, "floor");
  // Running, and untouched so far.
  ASSERT_TRUE(wait_until([&] { return link_->cameras().at(0).stats.frames > 0; }, 15s));
  EXPECT_EQ(relearns(), 0u);

  const auto done = relearn("floor");
  ASSERT_TRUE(done);
  EXPECT_TRUE(done->ok) << done->message;
  EXPECT_EQ(done->message, "relearning background of camera floor");
  EXPECT_TRUE(wait_until([&] { return relearns() == 1; }, kRelearnWithin))
      << "relearns " << relearns();

  const auto unknown = relearn("flor");
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->ok);
  EXPECT_EQ(unknown->message, "no camera named flor (known: floor)");

  const auto every = relearn("");
  ASSERT_TRUE(every);
  EXPECT_TRUE(every->ok) << every->message;
  EXPECT_EQ(every->message, "relearning background of every camera (floor)");
  EXPECT_TRUE(wait_until([&] { return relearns() == 2; }, kRelearnWithin))
      << "relearns " << relearns();
}

TEST_F(CameraCommandsTest, ARemoteCamerasSessionGetsTheCommand) {
  ASSERT_NO_FATAL_FAILURE(start(false));
  RawClient entrance(server_->port(), net::quantization_for(camera_scene(false)));
  RawClient stage(server_->port(), net::quantization_for(camera_scene(false)));
  ASSERT_TRUE(entrance.hello(Role::Vision, kVisionSecret).welcome);
  ASSERT_TRUE(stage.hello(Role::Vision, kVisionSecret).welcome);

  // Before any TrackSet names it, there is no such camera.
  const auto early = relearn("entrance");
  ASSERT_TRUE(early);
  EXPECT_FALSE(early->ok);
  EXPECT_EQ(early->message, "no camera named entrance (known: none)");

  ASSERT_TRUE(entrance.tcp.send(protocol::TrackSet{"entrance", 1, 1, {}}));
  ASSERT_TRUE(stage.tcp.send(protocol::TrackSet{"stage", 1, 1, {}}));
  ASSERT_TRUE(wait_until([&] { return server_->vision_cameras().size() == 2; }, 5s));

  const auto done = relearn("entrance");
  ASSERT_TRUE(done);
  EXPECT_TRUE(done->ok) << done->message;
  EXPECT_EQ(done->message, "relearning background of camera entrance");
  const auto got = entrance.tcp.wait_for<OperatorCommand>(3000ms);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->op, OperatorOp::RelearnBackground);
  EXPECT_EQ(got->text, "entrance");
  EXPECT_EQ(got->request_id, request_);
  EXPECT_FALSE(stage.tcp.wait_for<OperatorCommand>(200ms));  // not its camera

  const auto unknown = relearn("lobby");
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->ok);
  EXPECT_EQ(unknown->message, "no camera named lobby (known: entrance, stage)");
  EXPECT_FALSE(entrance.tcp.wait_for<OperatorCommand>(200ms));

  const auto every = relearn("");
  ASSERT_TRUE(every);
  EXPECT_TRUE(every->ok) << every->message;
  EXPECT_EQ(every->message, "relearning background of every camera (entrance, stage)");
  for (RawClient* v : {&entrance, &stage}) {
    const auto all = v->tcp.wait_for<OperatorCommand>(3000ms);
    ASSERT_TRUE(all);
    EXPECT_EQ(all->text, "");  // each session relearns every camera it runs
  }
}

}  // namespace
}  // namespace throng::test
