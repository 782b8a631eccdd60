// throng-server --http: the real executable serves the spectator page at / (the embedded
// assets, byte for byte) and its WebSocket at /ws beside /metrics and /health, on loopback; a
// WebSocket spectator streams the running show and shows in the metrics; with --no-net the
// page is still served and /ws is not there.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>

#include "integration/ws_test_client.hpp"
#include "support/child_process.hpp"
#include "throng/web/assets.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using throng::test::ChildProcess;
using throng::test::http_get;
using throng::test::logged_port;

// The value of a metric line "NAME VALUE" (NAME with its labels), or -1.
double metric(const std::string& text, const std::string& name) {
  return throng::test::metric_value(text, name).value_or(-1.0);
}

class WsServerCliTest : public ::testing::Test {
protected:
  void SetUp() override {
    tmp_ = fs::temp_directory_path() /
           ("throng_ws_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(tmp_);
  }
  void TearDown() override { fs::remove_all(tmp_); }
  fs::path tmp_;
};

TEST_F(WsServerCliTest, ServesThePageAndStreamsToAWebSocketSpectator) {
  ChildProcess p(THRONG_SERVER_EXE,
                 {"--port", "0", "--http", "0", "--threads", "1", "--seconds", "60"}, tmp_);
  ASSERT_TRUE(p.wait_for_output("http listening on ", Clock::now() + 60s)) << p.output();
  ASSERT_TRUE(p.wait_for_output("running:", Clock::now() + 60s)) << p.output();
  const auto http = logged_port(p.output(), "http listening on ");
  ASSERT_TRUE(http.has_value()) << p.output();

  // Every embedded file at its path, as it is; the old endpoints as before.
  for (const auto& asset : throng::web::assets()) {
    const auto r = http_get(*http, std::string(asset.path));
    EXPECT_EQ(r.status, 200) << asset.path;
    EXPECT_EQ(r.body, asset.body) << asset.path;
  }
  EXPECT_EQ(http_get(*http, "/health").status, 200);
  EXPECT_EQ(metric(http_get(*http, "/metrics").body, "throng_ws_clients"), 0.0);
  EXPECT_EQ(http_get(*http, "/ws").status, 426);

  p.drain();
  throng::test::WsSpectator first(*http);
  ASSERT_TRUE(first.hello());
  EXPECT_FALSE(first.welcome->scene.name.empty());
  EXPECT_FALSE(first.welcome->encrypted);
  throng::test::WsSpectator decoding(*http);
  ASSERT_TRUE(decoding.hello());
  ASSERT_TRUE(decoding.receive(30, 20000ms)) << p.output();
  EXPECT_EQ(decoding.decode_failures, 0u);
  EXPECT_GT(decoding.latest->agents.size(), 0u);

  // The metrics follow once a second; both spectators keep reading meanwhile.
  std::string m;
  const auto seen = Clock::now() + 10s;
  while (Clock::now() < seen) {
    m = http_get(*http, "/metrics").body;
    if (metric(m, "throng_ws_clients") == 2.0) break;
    for (int i = 0; i < 10; ++i) {
      first.pump(10ms);
      decoding.pump(10ms);
    }
  }
  EXPECT_EQ(metric(m, "throng_ws_clients"), 2.0) << m;
  EXPECT_EQ(metric(m, "throng_clients{role=\"spectator\"}"), 2.0) << m;
  EXPECT_EQ(metric(m, "throng_ws_bad_messages_total"), 0.0) << m;

  // Stopping the server says goodbye on the WebSocket too.
  p.send_signal(SIGINT);
  const auto until = Clock::now() + 10s;
  while (!decoding.ws.closed() && Clock::now() < until) decoding.pump(50ms);
  ASSERT_TRUE(decoding.bye.has_value());
  EXPECT_EQ(decoding.bye->reason, throng::protocol::ByeReason::ShuttingDown);
  const auto r = p.wait(30000ms);
  EXPECT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

// --http-allow-origin and --max-ws-clients reach the server; refusals show on /metrics.
TEST_F(WsServerCliTest, OriginsAndTheWebSocketCapFromTheCommandLine) {
  ChildProcess p(
      THRONG_SERVER_EXE,
      {"--port", "0", "--http", "0", "--threads", "1", "--seconds", "60", "--http-allow-origin",
       "http://a.example,http://b.example:81", "--max-ws-clients", "1"},
      tmp_);
  ASSERT_TRUE(p.wait_for_output("http listening on ", Clock::now() + 60s)) << p.output();
  ASSERT_TRUE(p.wait_for_output("running:", Clock::now() + 60s)) << p.output();
  const auto http = logged_port(p.output(), "http listening on ");
  ASSERT_TRUE(http.has_value()) << p.output();
  p.drain();
  {
    throng::test::WsClient foreign(*http, 0, "/ws", "http://evil.example");
    EXPECT_FALSE(foreign.ok());
    EXPECT_EQ(foreign.status(), 403u);
  }
  throng::test::WsSpectator listed(*http, {}, 0, "http://b.example:81");
  ASSERT_TRUE(listed.hello()) << p.output();
  throng::test::WsSpectator second(*http, {}, 0, "http://a.example");
  EXPECT_FALSE(second.hello());
  ASSERT_TRUE(second.reject.has_value());
  EXPECT_EQ(second.reject->code, throng::protocol::RejectCode::ServerFull);
  std::string m;
  const auto seen = Clock::now() + 10s;
  while (Clock::now() < seen) {
    m = http_get(*http, "/metrics").body;
    if (metric(m, "throng_ws_refusals_total{reason=\"full\"}") == 1.0) break;
    for (int i = 0; i < 10; ++i) listed.pump(10ms);
  }
  EXPECT_EQ(metric(m, "throng_ws_refusals_total{reason=\"origin\"}"), 1.0) << m;
  EXPECT_EQ(metric(m, "throng_ws_refusals_total{reason=\"full\"}"), 1.0) << m;
  EXPECT_EQ(metric(m, "throng_ws_refusals_total{reason=\"pending\"}"), 0.0) << m;
  p.send_signal(SIGINT);
  const auto r = p.wait(30000ms);
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST_F(WsServerCliTest, WithoutTheNetworkThePageIsServedAndThereIsNoSocket) {
  ChildProcess p(THRONG_SERVER_EXE,
                 {"--no-net", "--http", "0", "--threads", "1", "--seconds", "60"}, tmp_);
  ASSERT_TRUE(p.wait_for_output("http listening on ", Clock::now() + 60s)) << p.output();
  const auto http = logged_port(p.output(), "http listening on ");
  ASSERT_TRUE(http.has_value()) << p.output();
  EXPECT_EQ(http_get(*http, "/").status, 200);
  EXPECT_EQ(http_get(*http, "/ws").status, 404);
  EXPECT_EQ(http_get(*http, "/metrics").status, 200);
  p.send_signal(SIGINT);
  const auto r = p.wait(30000ms);
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace
