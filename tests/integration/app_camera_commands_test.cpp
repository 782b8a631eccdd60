// throng-server's answer to an operator's relearn-background, in process and on loopback: a
// real net::Server with an operator and raw vision processes connected, a local synthetic
// camera run by VisionLink, and take_commands() as the server's loop calls it. The local
// camera's runner really restarts its training (RunnerStats::relearns), a remote camera's
// session gets the command, the answer says how many vision processes were told, unknown
// names are refused with the names there are (counted, not cut off, when they are many).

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
#include "throng/protocol/camera_name.hpp"
#include "throng/protocol/version.hpp"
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

  // What the server's loop does with the commands it takes.
  void pump() {
    std::vector<net::Command> for_director;
    app::take_commands(*server_, link_.get(), &remote_, 0.0, for_director);
    for (const net::Command& c : for_director) {
      EXPECT_FALSE(std::holds_alternative<net::TracksReceived>(c));
      if (std::holds_alternative<net::OperatorRequest>(c)) ++to_director_;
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
  app::RemoteTracks remote_;
  uint32_t request_ = 0;
  int to_director_ = 0;  // operator commands passed on, to be recorded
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
  EXPECT_EQ(done->message, "relearning background of camera floor (0 vision processes told)");
  EXPECT_TRUE(wait_until([&] { return relearns() == 1; }, kRelearnWithin))
      << "relearns " << relearns();

  const auto unknown = relearn("flor");
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->ok);
  EXPECT_EQ(unknown->message, "no camera named flor (known: floor)");

  const auto every = relearn("");
  ASSERT_TRUE(every);
  EXPECT_TRUE(every->ok) << every->message;
  EXPECT_EQ(every->message,
            "relearning background of every camera (floor; 0 vision processes told)");
  EXPECT_TRUE(wait_until([&] { return relearns() == 2; }, kRelearnWithin))
      << "relearns " << relearns();
  EXPECT_EQ(to_director_, 3);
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
  EXPECT_EQ(done->message, "relearning background of camera entrance (1 vision process told)");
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
  EXPECT_EQ(every->message,
            "relearning background of every camera (entrance, stage; 2 vision processes told)");
  for (RawClient* v : {&entrance, &stage}) {
    const auto all = v->tcp.wait_for<OperatorCommand>(3000ms);
    ASSERT_TRUE(all);
    EXPECT_EQ(all->text, "");  // each session relearns every camera it runs
  }
}

// Two vision processes that give their cameras one name are both told, and the answer says so.
TEST_F(CameraCommandsTest, EveryProcessThatNamesTheCameraIsToldOnce) {
  ASSERT_NO_FATAL_FAILURE(start(false));
  RawClient a(server_->port(), net::quantization_for(camera_scene(false)));
  RawClient b(server_->port(), net::quantization_for(camera_scene(false)));
  ASSERT_TRUE(a.hello(Role::Vision, kVisionSecret).welcome);
  ASSERT_TRUE(b.hello(Role::Vision, kVisionSecret).welcome);
  ASSERT_TRUE(a.tcp.send(protocol::TrackSet{"door", 1, 1, {}}));
  ASSERT_TRUE(a.tcp.send(protocol::TrackSet{"hall", 1, 1, {}}));
  ASSERT_TRUE(b.tcp.send(protocol::TrackSet{"door", 1, 1, {}}));
  ASSERT_TRUE(wait_until([&] { return server_->vision_cameras().size() == 3; }, 5s));
  const auto done = relearn("door");
  ASSERT_TRUE(done);
  EXPECT_TRUE(done->ok) << done->message;
  EXPECT_EQ(done->message, "relearning background of camera door (2 vision processes told)");
  for (RawClient* v : {&a, &b}) {
    const auto got = v->tcp.wait_for<OperatorCommand>(3000ms);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->text, "door");
    EXPECT_FALSE(v->tcp.wait_for<OperatorCommand>(200ms));  // once
  }
  const auto every = relearn("");
  ASSERT_TRUE(every);
  EXPECT_EQ(every->message,
            "relearning background of every camera (door, hall; 2 vision processes told)");
}

// Many long names: the answer stays within the wire's text limit and says how many it left
// out, rather than being cut off mid-name by the encoder.
TEST_F(CameraCommandsTest, ALongListOfNamesIsCountedNotCutOff) {
  ASSERT_NO_FATAL_FAILURE(start(false));
  std::vector<std::unique_ptr<RawClient>> sessions;
  std::vector<std::string> names;
  while (names.size() < net::kMaxVisionCameras) {
    sessions.push_back(
        std::make_unique<RawClient>(server_->port(), net::quantization_for(camera_scene(false))));
    ASSERT_TRUE(sessions.back()->hello(Role::Vision, kVisionSecret).welcome);
    for (size_t k = 0; k < net::kMaxCamerasPerVisionSession; ++k) {
      std::string name = "camera-" + std::to_string(names.size()) + "-";
      name += std::string(protocol::kMaxCameraNameBytes - name.size(), 'n');
      ASSERT_TRUE(sessions.back()->tcp.send(protocol::TrackSet{name, 1, 1, {}}));
      names.push_back(std::move(name));
    }
    // Session by session, so that the server knows the names in this order.
    ASSERT_TRUE(wait_until([&] { return server_->vision_cameras().size() == names.size(); }, 10s));
  }

  const auto unknown = relearn(std::string(2000, 'z'));
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->ok);
  const std::string& m = unknown->message;
  EXPECT_LE(m.size(), protocol::kMaxTextBytes) << m;
  EXPECT_EQ(m.rfind("no camera named " + std::string(64, 'z') + "\u2026 (known: " + names[0] +
                        ", " + names[1] + ", ",
                    0),
            0u)
      << m;
  // Every name shown is whole, and the rest are counted.
  const size_t mark = m.rfind(", \u2026 ");
  ASSERT_NE(mark, std::string::npos) << m;
  size_t shown = 0;
  for (const std::string& n : names) shown += m.find(n) != std::string::npos ? 1 : 0;
  EXPECT_GT(shown, 5u);
  EXPECT_LT(shown, names.size());
  EXPECT_EQ(m.substr(mark), ", \u2026 " + std::to_string(names.size() - shown) + " more)") << m;

  const auto every = relearn("");
  ASSERT_TRUE(every);
  EXPECT_TRUE(every->ok);
  EXPECT_LE(every->message.size(), protocol::kMaxTextBytes);
  const std::string tail = " more; " + std::to_string(sessions.size()) + " vision processes told)";
  ASSERT_GE(every->message.size(), tail.size());
  EXPECT_EQ(every->message.substr(every->message.size() - tail.size()), tail) << every->message;
}

// A camera fusion takes on whose name is no camera name, or one another camera has too.
TEST(RemoteCameraWarning, NamesTheOtherHoldersAndRefusedNames) {
  const std::vector<net::VisionCamera> remote{{7, "door"}, {9, "door"}, {9, "hall"}, {7, "hall"}};
  EXPECT_FALSE(app::remote_camera_warning(9, "stage", nullptr, remote));
  EXPECT_EQ(app::remote_camera_warning(9, "door", nullptr, remote),
            "vision session 9 names its camera door, as does vision session 7: "
            "relearn-background door reaches them all");
  EXPECT_FALSE(app::remote_camera_warning(9, "hall", nullptr, {{9, "hall"}}));
  const auto bad = app::remote_camera_warning(9, "v4l2:/dev/video0\nfake log line", nullptr, {});
  ASSERT_TRUE(bad);
  EXPECT_NE(bad->find("\"v4l2:/dev/video0?fake log line\", which is no camera name"),
            std::string::npos)
      << *bad;
}

TEST_F(CameraCommandsTest, ARemoteCameraNamedLikeTheServersOwnIsWarnedAbout) {
  ASSERT_NO_FATAL_FAILURE(start(true));
  EXPECT_EQ(app::remote_camera_warning(4, "floor", link_.get(), {{4, "floor"}}),
            "vision session 4 names its camera floor, as does this server's camera: "
            "relearn-background floor reaches them all");
}

// A SceneDesc made in code may leave a camera unnamed (its place in the list names it) or name
// two alike (refused before any camera starts).
TEST(VisionLinkNames, UnnamedCamerasGetTheirDefaultAndDuplicatesAreRefused) {
  sim::SceneDesc scene = walled_scene("names", {{0, 0}, {20, 20}});
  scene.cameras.push_back({"synthetic:people=1,seed=1", "", "", "camera-1"});
  scene.cameras.push_back({"synthetic:people=1,seed=2", "", "", ""});
  auto clash = app::VisionLink::start(scene, app::VisionOptions{});
  ASSERT_FALSE(clash.ok());
  EXPECT_EQ(clash.error().message, "cameras 0 and 1 are both named camera-1");

  scene.cameras[0].name = "";
  auto named = app::VisionLink::start(scene, app::VisionOptions{});
  ASSERT_TRUE(named.ok()) << named.error().message;
  ASSERT_EQ((*named)->cameras().size(), 2u);
  EXPECT_EQ((*named)->cameras()[0].name, "camera-0");
  EXPECT_EQ((*named)->cameras()[1].name, "camera-1");

  scene.cameras[0].name = "north gate";
  auto bad = app::VisionLink::start(scene, app::VisionOptions{});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("its name \"north gate\" must be"), std::string::npos)
      << bad.error().message;
}

}  // namespace
}  // namespace throng::test
