// throng-operator as scripts run it, against the real throng-server (and throng-vision) as
// processes: a remote camera relearns its background when an operator names it, through the
// server; the answer is printed and the exit code says done, refused, not admitted, no server
// or no answer in time. Every child runs in a per-test temp dir, on 127.0.0.1 and ephemeral
// ports, under a deadline after which it is killed.

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/child_process.hpp"
#include "support/scene_builder.hpp"
#include "throng/net/server.hpp"
#include "throng/net/world_bridge.hpp"

namespace {

namespace fs = std::filesystem;
using throng::test::ChildProcess;
using throng::test::ChildResult;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const fs::path kSourceDir{THRONG_SOURCE_DIR};
constexpr const char* kOperatorSecret = "op-secret";
constexpr const char* kVisionSecret = "vision-secret";
constexpr auto kStart = 20s;  // a process to log its port, on a loaded 2-core machine
constexpr auto kRun = 30s;    // throng-operator's own --timeout-s is far shorter

class OperatorCliTest : public ::testing::Test {
protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "throng-operator-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    tmp_ = pattern;
  }
  void TearDown() override {
    vision_.reset();
    server_.reset();
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }

  ::testing::AssertionResult start_server(std::vector<std::string> args) {
    const std::string plaza = (kSourceDir / "content" / "scenes" / "plaza.json").string();
    args.insert(args.begin(), {"--scene", plaza, "--port", "0", "--operator-secret",
                               kOperatorSecret, "--seconds", "60", "--status-interval", "0.5"});
    server_ = std::make_unique<ChildProcess>(THRONG_SERVER_EXE, args, tmp_);
    if (!server_->wait_for_output("(tcp+udp)", Clock::now() + kStart))
      return ::testing::AssertionFailure() << "no port logged\n" << server_->output();
    const auto port = throng::test::logged_port(server_->output(), "listening on ", "(tcp+udp)");
    if (!port) return ::testing::AssertionFailure() << "bad port line\n" << server_->output();
    port_ = *port;
    return ::testing::AssertionSuccess();
  }

  ChildResult run_operator(std::vector<std::string> args, uint16_t port) {
    args.insert(args.begin(), {"--server", "127.0.0.1:" + std::to_string(port)});
    ChildProcess op(THRONG_OPERATOR_EXE, args, tmp_);
    if (server_) server_->drain();
    return op.wait(kRun);
  }
  ChildResult operate(std::vector<std::string> args) {
    args.insert(args.begin(), {"--secret", kOperatorSecret, "--timeout-s", "10"});
    return run_operator(args, port_);
  }

  std::string logs() const {
    return "--- server:\n" + (server_ ? server_->output() : "") + "--- vision:\n" +
           (vision_ ? vision_->output() : "");
  }

  fs::path tmp_;
  std::unique_ptr<ChildProcess> server_;
  std::unique_ptr<ChildProcess> vision_;
  uint16_t port_ = 0;
};

bool has_line(const std::string& output, const std::string& line) {
  return output.find(line + "\n") == 0 || output.find("\n" + line + "\n") != std::string::npos;
}

TEST_F(OperatorCliTest, ARemoteCameraRelearnsWhenAnOperatorNamesIt) {
  ASSERT_TRUE(start_server({"--no-vision", "--vision-secret", kVisionSecret}));
  vision_ = std::make_unique<ChildProcess>(
      THRONG_VISION_EXE,
      std::vector<std::string>{"--server", "127.0.0.1:" + std::to_string(port_), "--camera",
                               "synthetic:people=2,seed=3,realtime=1", "--camera-name", "entrance",
                               "--secret", kVisionSecret, "--seconds", "60"},
      tmp_);
  // Its TrackSets have named the camera on the server.
  ASSERT_TRUE(server_->wait_for_output("remote cameras 1", Clock::now() + kStart)) << logs();
  vision_->drain();
  EXPECT_EQ(vision_->output().find("background relearnt"), std::string::npos) << logs();

  const ChildResult done = operate({"relearn-background", "entrance"});
  ASSERT_TRUE(done.exited) << done.output;
  EXPECT_EQ(done.exit_code, 0) << done.output;
  EXPECT_TRUE(
      has_line(done.output, "relearning background of camera entrance (1 vision process told)"))
      << done.output;
  // The vision process got it and its runner restarted the training (its status line says so).
  EXPECT_TRUE(vision_->wait_for_output("background relearnt 1x", Clock::now() + kStart)) << logs();
  EXPECT_TRUE(server_->wait_for_output("relearn-background -> done", Clock::now() + 5s)) << logs();

  const ChildResult unknown = operate({"relearn-background", "lobby"});
  ASSERT_TRUE(unknown.exited) << unknown.output;
  EXPECT_EQ(unknown.exit_code, 1) << unknown.output;
  EXPECT_TRUE(has_line(unknown.output, "no camera named lobby (known: entrance)"))
      << unknown.output;
}

TEST_F(OperatorCliTest, ExitCodesSayDoneRefusedOrNotAdmitted) {
  ASSERT_TRUE(start_server({"--camera", "none"}));
  const ChildResult paused = operate({"pause"});
  ASSERT_TRUE(paused.exited) << paused.output;
  EXPECT_EQ(paused.exit_code, 0) << paused.output;
  EXPECT_TRUE(has_line(paused.output, "paused")) << paused.output;
  const ChildResult again = operate({"pause"});
  ASSERT_TRUE(again.exited) << again.output;
  EXPECT_EQ(again.exit_code, 1) << again.output;
  EXPECT_TRUE(has_line(again.output, "already paused")) << again.output;
  const ChildResult mode = operate({"set-mode", "herding"});
  EXPECT_TRUE(mode.exited && mode.exit_code == 0) << mode.output;
  EXPECT_TRUE(has_line(mode.output, "mode herding")) << mode.output;
  const ChildResult none = operate({"relearn-background"});
  EXPECT_TRUE(none.exited && none.exit_code == 1) << none.output;
  EXPECT_TRUE(has_line(none.output, "no cameras to relearn")) << none.output;
  // Ids are u32 on the wire: one from 2^31 on is sent as it is, and the server's refusal names
  // the very id (there is no such session or agent).
  const ChildResult kick = operate({"kick", "4294967295"});
  EXPECT_TRUE(kick.exited && kick.exit_code == 1) << kick.output;
  EXPECT_TRUE(has_line(kick.output, "no session 4294967295")) << kick.output;
  const ChildResult despawn = operate({"despawn", "2147483648"});
  EXPECT_TRUE(despawn.exited && despawn.exit_code == 1) << despawn.output;
  EXPECT_TRUE(has_line(despawn.output, "no agent 2147483648")) << despawn.output;
  const ChildResult negative = operate({"kick", "-1"});
  EXPECT_TRUE(negative.exited && negative.exit_code != 0 && negative.exit_code != 1)
      << negative.output;

  const ChildResult intruder = run_operator({"--secret", "guess", "resume"}, port_);
  ASSERT_TRUE(intruder.exited) << intruder.output;
  EXPECT_EQ(intruder.exit_code, 4) << intruder.output;
  EXPECT_NE(intruder.output.find("credentials"), std::string::npos) << intruder.output;
}

TEST_F(OperatorCliTest, NoServerOrNoAnswerEndsWithinTheTimeout) {
  // A port nobody listens on: taken from the kernel, then closed.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  const uint16_t closed = ntohs(a.sin_port);
  ::close(fd);
  const ChildResult nobody = run_operator({"--timeout-s", "2", "reset"}, closed);
  ASSERT_TRUE(nobody.exited) << nobody.output;
  EXPECT_EQ(nobody.exit_code, 3) << nobody.output;

  // A server that welcomes the operator and never answers (its commands are never taken).
  const throng::sim::SceneDesc scene = throng::test::walled_scene("silent", {{0, 0}, {10, 10}});
  throng::net::ServerConfig config;
  config.port = 0;
  config.operator_secret = kOperatorSecret;
  auto silent = throng::net::Server::start(config, throng::net::describe_scene(scene),
                                           throng::net::quantization_for(scene));
  ASSERT_TRUE(silent.ok()) << silent.error().message;
  const auto t0 = Clock::now();
  const ChildResult mute =
      run_operator({"--secret", kOperatorSecret, "--timeout-s", "1", "relearn-background", "x"},
                   (*silent)->port());
  ASSERT_TRUE(mute.exited) << mute.output;
  EXPECT_EQ(mute.exit_code, 5) << mute.output;
  EXPECT_NE(mute.output.find("no answer"), std::string::npos) << mute.output;
  EXPECT_LT(Clock::now() - t0, 10s);

  const ChildResult bad = run_operator({"pause"}, 0);  // port 0 is no HOST:PORT
  ASSERT_TRUE(bad.exited) << bad.output;
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
}

}  // namespace
