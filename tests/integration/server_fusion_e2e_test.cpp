// The seed's "vision on an embedded device, simulation on a remote computer", end to end and
// seen as an operator sees it, through /metrics and /health: a throng-vision process feeds
// throng-server over loopback and its people become tracked agents; the camera host dies
// (SIGKILL) and its people become ghosts while the show goes on; it comes back and they are
// tracked again. Also the endpoints' format, and --camera none.
// Every child runs in a per-test temp dir, on 127.0.0.1 and ephemeral ports, every wait is
// bounded, and the destructors kill whatever still runs.

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/child_process.hpp"

namespace {

namespace fs = std::filesystem;
using throng::test::ChildProcess;
using throng::test::http_get;
using throng::test::metric_value;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const fs::path kSourceDir{THRONG_SOURCE_DIR};
const std::string kTracked = R"(throng_agents{kind="tracked"})";
const std::string kGhosts = R"(throng_agents{kind="ghost"})";
const std::string kSecret = "e2e-vision-secret";
// Six people walking near the middle of plaza's floor, at real time.
const std::string kCamera = "synthetic:people=6,seed=3,realtime=1,cx=20,cy=15";

// Generous for a loaded 2-core machine; a healthy run needs a few seconds.
constexpr auto kStart = 20s;   // a process to log its port
constexpr auto kTracks = 15s;  // a fresh camera's people to become tracked agents
constexpr auto kGhosted = 6s;  // fusion's late time is 0.5 s on plaza
constexpr auto kExit = 20s;

class FusionE2eTest : public ::testing::Test {
protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "throng-fusion-e2e-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    tmp_ = pattern;
    // A short codebook training (1 s at 30 fps) so that tracks appear within seconds.
    std::ofstream(tmp_ / "vision.json")
        << R"({"codebook": {"training_frames": 30}, "tracker": {"hits_to_confirm": 3}})";
  }
  void TearDown() override {
    vision_.reset();
    server_.reset();
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }

  static std::string plaza() { return (kSourceDir / "content" / "scenes" / "plaza.json").string(); }

  // Starts the server and reads its ports from the log; false (with the log) on failure.
  ::testing::AssertionResult start_server(std::vector<std::string> args) {
    args.insert(args.begin(), {"--scene", plaza(), "--http", "0", "--seconds", "60"});
    server_ = std::make_unique<ChildProcess>(THRONG_SERVER_EXE, args, tmp_);
    if (!server_->wait_for_output("http listening on ", Clock::now() + kStart)) {
      return ::testing::AssertionFailure() << "no http port logged\n" << server_->output();
    }
    server_->wait_for_output("\n", Clock::now() + 1s);  // the rest of that line
    const bool net = std::find(args.begin(), args.end(), "--no-net") == args.end();
    if (net && !server_->wait_for_output("(tcp+udp)", Clock::now() + kStart)) {
      return ::testing::AssertionFailure() << "no port logged\n" << server_->output();
    }
    const auto http = throng::test::logged_port(server_->output(), "http listening on ");
    if (!http) return ::testing::AssertionFailure() << "bad http line\n" << server_->output();
    http_port_ = *http;
    if (net) {
      const auto port = throng::test::logged_port(server_->output(), "listening on ", "(tcp+udp)");
      if (!port) return ::testing::AssertionFailure() << "bad port line\n" << server_->output();
      port_ = *port;
    }
    return ::testing::AssertionSuccess();
  }

  void start_vision() {
    vision_ = std::make_unique<ChildProcess>(
        THRONG_VISION_EXE,
        std::vector<std::string>{"--server", "127.0.0.1:" + std::to_string(port_), "--camera",
                                 kCamera, "--vision-config", (tmp_ / "vision.json").string(),
                                 "--secret", kSecret, "--seconds", "60"},
        tmp_);
  }

  // Keeps the children's pipes from filling while the test polls.
  void drain() {
    if (server_) server_->drain();
    if (vision_) vision_->drain();
  }

  std::string metrics() {
    drain();
    return http_get(http_port_, "/metrics").body;
  }

  // Polls /metrics until `ok` holds for it, or `within`; returns the last text it saw.
  std::optional<std::string> wait_metrics(const std::function<bool(const std::string&)>& ok,
                                          std::chrono::milliseconds within) {
    const auto until = Clock::now() + within;
    std::string text;
    while (Clock::now() < until) {
      text = metrics();
      if (ok(text)) return text;
      std::this_thread::sleep_for(100ms);
    }
    last_ = text;
    return std::nullopt;
  }

  static double value(const std::string& text, const std::string& series) {
    return metric_value(text, series).value_or(-1);
  }

  std::string logs() const {
    return "--- server:\n" + (server_ ? server_->output() : "") + "--- vision:\n" +
           (vision_ ? vision_->output() : "") + "--- last /metrics:\n" + last_;
  }

  // The "ticks" field of /health, or -1.
  long health_ticks() {
    drain();
    const auto h = http_get(http_port_, "/health");
    const size_t at = h.body.find("\"ticks\":");
    return at == std::string::npos ? -1 : std::strtol(h.body.c_str() + at + 8, nullptr, 10);
  }

  fs::path tmp_;
  std::unique_ptr<ChildProcess> server_;
  std::unique_ptr<ChildProcess> vision_;
  uint16_t port_ = 0;
  uint16_t http_port_ = 0;
  std::string last_;
};

const auto tracked_at_least = [](double n) {
  return [n](const std::string& t) { return metric_value(t, kTracked).value_or(-1) >= n; };
};

TEST_F(FusionE2eTest, RemoteVisionFeedsTrackedAgents) {
  ASSERT_TRUE(start_server({"--port", "0", "--no-vision", "--vision-secret", kSecret}));
  ASSERT_EQ(value(metrics(), kTracked), 0) << logs();  // no camera of its own
  start_vision();
  ASSERT_TRUE(wait_metrics(tracked_at_least(2), kTracks)) << logs();
  // The status line (once a second) names the remote camera too.
  EXPECT_TRUE(server_->wait_for_output("remote cameras 1", Clock::now() + 5s)) << logs();
  vision_->send_signal(SIGINT);  // a clean stop: exit 0
  const auto v = vision_->wait(kExit);
  EXPECT_TRUE(v.exited && v.exit_code == 0) << v.output;
}

TEST_F(FusionE2eTest, CameraHostDiesPeopleBecomeGhostsShowGoesOnAndRecovers) {
  ASSERT_TRUE(start_server({"--port", "0", "--no-vision", "--vision-secret", kSecret}));
  start_vision();
  const auto before = wait_metrics(tracked_at_least(2), kTracks);
  ASSERT_TRUE(before) << logs();
  const double tracked_before = value(*before, kTracked);

  vision_->kill_now();  // the camera host loses power: no Bye, the TCP connection just ends
  const auto ghosted = wait_metrics(
      [&](const std::string& t) {
        return value(t, kGhosts) > 0 && value(t, kTracked) < tracked_before;
      },
      kGhosted);
  ASSERT_TRUE(ghosted) << "tracked people did not become ghosts\n" << logs();

  // The show goes on: the server answers and keeps ticking without its camera.
  const long t0 = health_ticks();
  std::this_thread::sleep_for(500ms);
  const long t1 = health_ticks();
  ASSERT_GT(t0, 0) << logs();
  EXPECT_GT(t1, t0 + 10) << logs();  // 60 Hz: about 30 ticks in half a second

  start_vision();  // the camera comes back (a new process, a new session)
  ASSERT_TRUE(wait_metrics(tracked_at_least(2), kTracks)) << "no recovery\n" << logs();
  server_->send_signal(SIGINT);
  const auto s = server_->wait(kExit);
  EXPECT_TRUE(s.exited && s.exit_code == 0) << s.output;
}

TEST_F(FusionE2eTest, HealthIsJsonAndMetricsCountersMove) {
  ASSERT_TRUE(start_server({"--no-net", "--camera", "none"}));
  const auto health = http_get(http_port_, "/health");
  ASSERT_EQ(health.status, 200) << logs();
  EXPECT_EQ(health.body.rfind("{\"status\":\"", 0), 0u) << health.body;
  EXPECT_NE(health.body.find("\"ticks\":"), std::string::npos) << health.body;
  EXPECT_EQ(health.body.back() == '\n' ? health.body[health.body.size() - 2] : health.body.back(),
            '}')
      << health.body;

  const auto first = http_get(http_port_, "/metrics");
  ASSERT_EQ(first.status, 200) << logs();
  EXPECT_NE(first.body.find("# TYPE throng_tick_seconds histogram"), std::string::npos)
      << first.body;
  EXPECT_NE(first.body.find("# TYPE throng_ticks_total counter"), std::string::npos) << first.body;
  std::this_thread::sleep_for(400ms);
  const auto second = http_get(http_port_, "/metrics");
  ASSERT_EQ(second.status, 200);
  EXPECT_GT(value(second.body, "throng_ticks_total"), value(first.body, "throng_ticks_total") + 5)
      << first.body << "\n---\n"
      << second.body;
  EXPECT_GT(value(second.body, "throng_tick_seconds_count"),
            value(first.body, "throng_tick_seconds_count"));
  EXPECT_GT(value(second.body, R"(throng_agents{kind="virtual"})"), 100) << second.body;
  EXPECT_EQ(http_get(http_port_, "/no-such-page").status, 404);
}

TEST_F(FusionE2eTest, CameraNoneRunsWithoutVision) {
  // plaza's own synthetic camera needs about 3.3 s of training before its first tracks; watch
  // for longer than that, so a camera that ran anyway would be seen.
  ASSERT_TRUE(start_server({"--no-net", "--camera", "none", "--status-interval", "0.5"}));
  const auto until = Clock::now() + 5s;
  double max_tracked = 0;
  int scrapes = 0;
  while (Clock::now() < until) {
    const std::string text = metrics();
    ASSERT_GE(value(text, kTracked), 0) << text;
    max_tracked = std::max(max_tracked, value(text, kTracked));
    ++scrapes;
    std::this_thread::sleep_for(250ms);
  }
  EXPECT_GT(scrapes, 5);
  EXPECT_EQ(max_tracked, 0) << logs();
  server_->send_signal(SIGINT);
  const auto s = server_->wait(kExit);
  ASSERT_TRUE(s.exited && s.exit_code == 0) << s.output;
  EXPECT_EQ(s.output.find("vision: camera"), std::string::npos) << s.output;
  EXPECT_EQ(s.output.find(" | vision "), std::string::npos) << s.output;
  EXPECT_NE(s.output.find("people: now 0 tracked"), std::string::npos) << s.output;
}

}  // namespace
