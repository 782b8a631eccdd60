// Runs the real throng-vision executable: its exit codes for a bad --server, a camera that can
// never work and refused credentials, and a synthetic camera feeding an in-process server over
// loopback (the remote-vision path end to end). Every child runs under a deadline after which
// it is killed, so a hang fails the test instead of hanging it.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "support/scene_builder.hpp"
#include "throng/net/server.hpp"
#include "throng/net/world_bridge.hpp"

namespace throng::test {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr auto kRunTimeout = 60s;  // only a hang reaches it, even under sanitizers

struct RunResult {
  int exit_code = -1;
  bool exited = false;
  std::string output;
};

// Runs throng-vision with `args` to completion (or kills it at the deadline), collecting its
// output; `while_running` is called repeatedly meanwhile.
RunResult run_vision(const std::vector<std::string>& args,
                     const std::function<void()>& while_running = {}) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
  std::vector<std::string> all{THRONG_VISION_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(fds[1]);
  RunResult r;
  const auto deadline = Clock::now() + kRunTimeout;
  bool open = true;
  while (open) {
    if (Clock::now() > deadline) {
      kill(pid, SIGKILL);
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, 20) > 0) {
      char buf[4096];
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n <= 0) open = false;
      if (n > 0) r.output.append(buf, static_cast<size_t>(n));
    }
    if (while_running) while_running();
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exited = WIFEXITED(status);
  if (r.exited) r.exit_code = WEXITSTATUS(status);
  return r;
}

std::unique_ptr<net::Server> start_server(const std::string& vision_secret) {
  const sim::SceneDesc scene = walled_scene("vision cli", {{0, 0}, {20, 20}});
  net::ServerConfig config;
  config.port = 0;
  config.vision_secret = vision_secret;
  auto s = net::Server::start(config, net::describe_scene(scene), net::quantization_for(scene));
  EXPECT_TRUE(s.ok()) << s.error().message;
  return s.ok() ? std::move(*s) : nullptr;
}

TEST(VisionCli, BadServerAddressExitsTwo) {
  for (const char* bad : {"localhost", "127.0.0.1:", ":7777", "127.0.0.1:0", "h:99999", "h:7x"}) {
    const RunResult r = run_vision({"--server", bad, "--camera", "synthetic:", "--seconds", "5"});
    ASSERT_TRUE(r.exited) << r.output;
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("HOST:PORT"), std::string::npos) << r.output;
  }
}

TEST(VisionCli, CameraThatCanNeverWorkExitsFive) {
  const RunResult scheme =
      run_vision({"--server", "127.0.0.1:9", "--camera", "bogus:cam", "--seconds", "5"});
  ASSERT_TRUE(scheme.exited) << scheme.output;
  EXPECT_EQ(scheme.exit_code, 5) << scheme.output;
  EXPECT_NE(scheme.output.find("bogus:cam"), std::string::npos) << scheme.output;
  const RunResult no_file =
      run_vision({"--server", "127.0.0.1:9", "--camera", "file:/nope.mp4", "--camera-file",
                  "/nonexistent/camera.json", "--seconds", "5"});
  ASSERT_TRUE(no_file.exited) << no_file.output;
  EXPECT_EQ(no_file.exit_code, 5) << no_file.output;
  const RunResult no_config =
      run_vision({"--server", "127.0.0.1:9", "--camera", "synthetic:", "--vision-config",
                  "/nonexistent/vision.json", "--seconds", "5"});
  ASSERT_TRUE(no_config.exited) << no_config.output;
  EXPECT_EQ(no_config.exit_code, 5) << no_config.output;
}

TEST(VisionCli, MissingRequiredOptionsAreUsageErrors) {
  const RunResult r = run_vision({"--camera", "synthetic:"});
  ASSERT_TRUE(r.exited);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--server"), std::string::npos) << r.output;
}

TEST(VisionCli, CameraNameNamesTheTrackSetsAndMustBeUrlSafe) {
  auto server = start_server("s3cret");
  ASSERT_TRUE(server);
  const std::string where = "127.0.0.1:" + std::to_string(server->port());
  std::vector<std::string> cameras;
  const RunResult r =
      run_vision({"--server", where, "--camera", "synthetic:people=1", "--camera-name",
                  "stage-left", "--secret", "s3cret", "--seconds", "3"},
                 [&] {
                   for (auto& c : server->take_commands()) {
                     if (auto* t = std::get_if<net::TracksReceived>(&c))
                       cameras.push_back(t->tracks.camera);
                   }
                 });
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  ASSERT_FALSE(cameras.empty()) << r.output;
  for (const std::string& c : cameras) EXPECT_EQ(c, "stage-left");

  // A bad name is bad configuration: exit 5, which throng-vision.service does not restart on
  // (CLI11's usage codes it would, for ever).
  const RunResult bad = run_vision({"--server", where, "--camera", "synthetic:", "--camera-name",
                                    "stage left", "--seconds", "3"});
  ASSERT_TRUE(bad.exited) << bad.output;
  EXPECT_EQ(bad.exit_code, 5) << bad.output;
  EXPECT_NE(bad.output.find("--camera-name 'stage left': must be"), std::string::npos)
      << bad.output;

  // Empty, as the service passes an unset setting: the name is made from the URI.
  cameras.clear();
  const RunResult unnamed =
      run_vision({"--server", where, "--camera", "synthetic:people=1", "--camera-name", "",
                  "--secret", "s3cret", "--seconds", "3"},
                 [&] {
                   for (auto& c : server->take_commands()) {
                     if (auto* t = std::get_if<net::TracksReceived>(&c))
                       cameras.push_back(t->tracks.camera);
                   }
                 });
  ASSERT_TRUE(unnamed.exited) << unnamed.output;
  EXPECT_EQ(unnamed.exit_code, 0) << unnamed.output;
  ASSERT_FALSE(cameras.empty()) << unnamed.output;
  for (const std::string& c : cameras) EXPECT_EQ(c, "synthetic-people-1");
}

TEST(VisionCli, RefusedCredentialsExitFour) {
  auto server = start_server("right");
  ASSERT_TRUE(server);
  const std::string where = "127.0.0.1:" + std::to_string(server->port());
  const RunResult r = run_vision({"--server", where, "--camera", "synthetic:people=2", "--secret",
                                  "wrong", "--seconds", "30"});
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("vision credentials refused"), std::string::npos) << r.output;
}

TEST(VisionCli, SyntheticCameraFeedsTheServerOverLoopback) {
  auto server = start_server("s3cret");
  ASSERT_TRUE(server);
  const std::string where = "127.0.0.1:" + std::to_string(server->port());
  std::vector<net::TracksReceived> got;
  // A short background training, so that tracks are confirmed within the run even where the
  // vision stage is slow (sanitizers): 30 frames, confirmed after 3.
  const std::filesystem::path config =
      std::filesystem::temp_directory_path() /
      ("throng_vision_cli_" + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(config);
    out << R"({"codebook": {"training_frames": 30}, "tracker": {"hits_to_confirm": 3}})";
  }
  const RunResult r =
      run_vision({"--server", where, "--camera", "synthetic:people=4,seed=3", "--vision-config",
                  config.string(), "--name", "cam-box", "--secret", "s3cret", "--seconds", "5"},
                 [&] {
                   for (auto& c : server->take_commands()) {
                     if (auto* t = std::get_if<net::TracksReceived>(&c))
                       got.push_back(std::move(*t));
                   }
                 });
  std::filesystem::remove(config);
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  ASSERT_GE(got.size(), 10u) << r.output;
  bool confirmed = false;
  for (size_t i = 0; i < got.size(); ++i) {
    // No --camera-name: one made from the URI, the same on every connection.
    EXPECT_EQ(got[i].tracks.camera, "synthetic-people-4-seed-3");
    if (i > 0) {
      EXPECT_GT(got[i].tracks.sequence, got[i - 1].tracks.sequence);
      EXPECT_GE(got[i].tracks.capture_unix_us + 50'000, got[i - 1].tracks.capture_unix_us);
    }
    // Captured before it arrived, and not long before (same host, same clock).
    EXPECT_LE(got[i].tracks.capture_unix_us, got[i].received_unix_us + 5000);
    EXPECT_GE(got[i].tracks.capture_unix_us + 2'000'000, got[i].received_unix_us);
    for (const auto& t : got[i].tracks.tracks) {
      confirmed = confirmed || t.state == protocol::TrackState::Confirmed;
      EXPECT_LT(std::fabs(t.x) + std::fabs(t.y), 1000.0f);  // metres on a floor, not pixels
    }
  }
  EXPECT_TRUE(confirmed) << "no confirmed track in " << got.size() << " sets";
  EXPECT_NE(r.output.find("connected (session"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace throng::test
