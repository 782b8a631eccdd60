// throng-client --window: without a display it fails at start with the renderer's exit code
// and a message (never a crash); under a virtual X server (xvfb-run, when installed) it
// connects, draws in its window until --seconds end, and exits 0.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>

#include "client_app_support.hpp"

namespace {

using namespace throng;
using namespace std::chrono_literals;
using test::ClientAppDir;

constexpr int kRender = 3;

// Unsets an environment variable for the test's lifetime (the child inherits the test's
// environment).
class EnvUnset {
public:
  explicit EnvUnset(const char* name) : name_(name) {
    if (const char* v = std::getenv(name)) saved_ = v;
    ::unsetenv(name);
  }
  ~EnvUnset() {
    if (saved_) ::setenv(name_, saved_->c_str(), 1);
  }
  EnvUnset(const EnvUnset&) = delete;
  EnvUnset& operator=(const EnvUnset&) = delete;

private:
  const char* name_;
  std::optional<std::string> saved_;
};

render::SnapshotFile tiny_snapshot() {
  render::SnapshotFile s;
  s.plan.max_x = 10;
  s.plan.max_y = 10;
  render::AgentInstance a;
  a.id = 1;
  a.x = 5;
  a.y = 5;
  s.agents.push_back(a);
  return s;
}

TEST(ClientAppWindow, NoDisplayIsARenderError) {
  const EnvUnset display("DISPLAY"), wayland("WAYLAND_DISPLAY");
  ClientAppDir dir;
  render::write_snapshot_file(dir.file("s.json"), tiny_snapshot());
  const auto r = test::run_client({"--snapshot", "s.json", "--window"}, dir);
  ASSERT_TRUE(r.exited) << r.output;  // no crash
  EXPECT_EQ(r.exit_code, kRender) << r.output;
  EXPECT_NE(r.output.find("window"), std::string::npos) << r.output;
}

TEST(ClientAppWindow, DrawsInAWindowUnderAVirtualXServer) {
  const std::filesystem::path xvfb_run = "/usr/bin/xvfb-run";
  if (!std::filesystem::exists(xvfb_run)) GTEST_SKIP() << "no xvfb-run (package xvfb)";
  std::string error;
  auto server = test::SimServer::start({}, error);
  ASSERT_TRUE(server) << error;
  ClientAppDir dir;
  test::close_on_exec_all();
  test::ChildProcess client(
      xvfb_run.string(),
      {"-a", "-s", "-screen 0 800x600x24", THRONG_CLIENT_EXE, "--server",
       "127.0.0.1:" + std::to_string(server->port()), "--window", "--width", "640", "--height",
       "360", "--seconds", "2", "--role", "player", "--save-snapshot", "w.json"},
      dir.path());
  const auto r = client.wait(60s);
  ASSERT_TRUE(r.exited) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("connection: streaming"), std::string::npos) << r.output;
  const auto saved = render::read_snapshot_file(dir.file("w.json"));
  EXPECT_GE(saved.agents.size(), 200u);  // the yard's 200 and the player's leader
}

}  // namespace
