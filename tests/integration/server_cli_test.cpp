// Runs the real throng-server executable: exit codes, the summary line, error messages for
// bad scenes, clean shutdown on signals, and the network port it listens on. Every child runs
// in a temp dir of its own (so it can never write into the repository) and under a deadline
// after which it is killed, so a hung server fails the test instead of hanging it. Tests run
// in parallel, so every server listens on an ephemeral port (--port 0) unless a test says
// otherwise.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/child_process.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Generous for a healthy run, even under sanitizers; only a hang should ever reach them.
constexpr auto kRunTimeout = 120s;

const fs::path kSourceDir{THRONG_SOURCE_DIR};

using throng::test::ChildProcess;
using RunResult = throng::test::ChildResult;

// Arguments for the server under test: never the fixed default port (tests run in parallel).
std::vector<std::string> with_free_port(std::vector<std::string> args) {
  if (std::find(args.begin(), args.end(), "--port") == args.end()) {
    args.insert(args.end(), {"--port", "0"});
  }
  return args;
}

// throng-server as a child process whose stdout and stderr go to one pipe the test reads.
class ServerProcess : public ChildProcess {
public:
  ServerProcess(const std::vector<std::string>& args, const fs::path& cwd)
      : ChildProcess(THRONG_SERVER_EXE, with_free_port(args), cwd) {}
};

// The number after `key` in the summary line, or -1 when there is no summary or no key.
// (Plain string search: GCC 12 reports false maybe-uninitialized errors inside std::regex
// under -O2 with sanitizers, which the asan preset turns into build failures.)
double summary_value(const std::string& output, const std::string& key) {
  const size_t line = output.find("summary: ");
  if (line == std::string::npos) return -1;
  const size_t end = output.find('\n', line);
  const size_t at = output.find(key, line);
  if (at == std::string::npos || at > end) return -1;
  return std::strtod(output.c_str() + at + key.size(), nullptr);
}

long summary_ticks(const std::string& output) {
  return static_cast<long>(summary_value(output, "summary: ticks "));
}

// Wall seconds of the run loop reported by the summary line, or -1.
double summary_wall_s(const std::string& output) {
  return summary_value(output, ", wall ");
}

class ServerCliTest : public ::testing::Test {
protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "throng-server-test-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr) << "mkdtemp failed";
    tmp_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    if (!tmp_.empty()) fs::remove_all(tmp_, ec);
  }

  RunResult run(const std::vector<std::string>& args,
                std::chrono::milliseconds timeout = kRunTimeout) {
    ServerProcess p{args, tmp_};
    return p.wait(timeout);
  }

  fs::path write_file(const std::string& name, const std::string& text) const {
    const fs::path path = tmp_ / name;
    std::ofstream{path} << text;
    return path;
  }

  static std::string scene(const std::string& name) {
    return (kSourceDir / "content" / "scenes" / name).string();
  }

  fs::path tmp_;
};

// Exited by itself, in time, with a code (any code when `code` is -1).
::testing::AssertionResult exited_with(const RunResult& r, int code) {
  if (r.timed_out) return ::testing::AssertionFailure() << "timed out, killed\n" << r.output;
  if (!r.exited) {
    return ::testing::AssertionFailure() << "killed by signal " << r.term_signal << "\n"
                                         << r.output;
  }
  if (code >= 0 && r.exit_code != code) {
    return ::testing::AssertionFailure()
           << "exit code " << r.exit_code << ", expected " << code << "\n"
           << r.output;
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult exited_ok(const RunResult& r) {
  return exited_with(r, 0);
}

TEST_F(ServerCliTest, DefaultScenePlazaFromAnyDirectoryRunsExactTicks) {
  // No --scene: the default path resolves through the source tree although cwd is a temp dir.
  const RunResult r = run({"--ticks", "120", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_ok(r));
  EXPECT_EQ(summary_ticks(r.output), 120) << r.output;
  EXPECT_NE(r.output.find("plaza.json"), std::string::npos) << r.output;
}

TEST_F(ServerCliTest, CorridorRunsExactTicks) {
  const RunResult r = run({"--scene", scene("corridor.json"), "--ticks", "120",
                           "--as-fast-as-possible", "--threads", "2"});
  ASSERT_TRUE(exited_ok(r));
  EXPECT_EQ(summary_ticks(r.output), 120) << r.output;
}

// --sim-backend gpu on this machine's OpenGL (llvmpipe in CI): the same exact tick count, and
// the log says where the crowd is stepped.
TEST_F(ServerCliTest, GpuBackendRunsExactTicksAndSaysSo) {
  const RunResult r = run({"--scene", scene("corridor.json"), "--ticks", "90",
                           "--as-fast-as-possible", "--sim-backend", "gpu", "--no-net"});
  ASSERT_TRUE(exited_ok(r));
  EXPECT_EQ(summary_ticks(r.output), 90) << r.output;
  EXPECT_NE(r.output.find("simulation on the GPU: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(", sim gpu, "), std::string::npos) << r.output;
}

// No suitable context (forced here): a warning that names the reason, then the CPU runs it.
TEST_F(ServerCliTest, GpuBackendFallsBackToTheCpuWithAWarning) {
  setenv("THRONG_GPU_DISABLE", "1", 1);
  const RunResult r = run({"--scene", scene("corridor.json"), "--ticks", "60",
                           "--as-fast-as-possible", "--sim-backend", "gpu", "--no-net"});
  unsetenv("THRONG_GPU_DISABLE");
  ASSERT_TRUE(exited_ok(r));
  EXPECT_EQ(summary_ticks(r.output), 60) << r.output;
  EXPECT_NE(r.output.find("--sim-backend gpu is not in use: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("THRONG_GPU_DISABLE"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(", sim cpu, "), std::string::npos) << r.output;
}

// A recording made on the GPU replays tick-exact on the GPU (the hint says how); on the CPU it
// diverges (the plaza's walking crowd: the backends agree only statistically), and the error
// says why.
TEST_F(ServerCliTest, AGpuRecordingReplaysOnTheGpuAndSaysWhyNotOnTheCpu) {
  const std::string rec = (tmp_ / "gpu.rec").string();
  const RunResult made =
      run({"--scene", scene("plaza.json"), "--ticks", "60", "--as-fast-as-possible",
           "--sim-backend", "gpu", "--no-net", "--record", rec});
  ASSERT_TRUE(exited_ok(made));
  EXPECT_NE(made.output.find("replay: throng-server --replay " + rec + " --sim-backend gpu"),
            std::string::npos)
      << made.output;
  const RunResult same = run({"--replay", rec, "--sim-backend", "gpu", "--no-net"});
  ASSERT_TRUE(exited_ok(same));
  EXPECT_EQ(summary_ticks(same.output), 60) << same.output;
  const RunResult other = run({"--replay", rec, "--no-net"});
  EXPECT_TRUE(exited_with(other, 6));
  EXPECT_NE(other.output.find("replay diverged"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("this replay: sim cpu"), std::string::npos) << other.output;
}

TEST_F(ServerCliTest, BrokenSceneNamesFileAndJsonPathAndExits2) {
  const fs::path broken =
      write_file("broken_scene.json", R"({"bounds": {"min": [0,0], "max": "oops"}})");
  const RunResult r = run({"--scene", broken.string(), "--ticks", "1", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(r, 2));
  EXPECT_NE(r.output.find("broken_scene.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/bounds/max"), std::string::npos) << r.output;
  EXPECT_EQ(summary_ticks(r.output), -1) << r.output;
}

TEST_F(ServerCliTest, MissingSceneFileFailsWithClearMessage) {
  const std::string missing = (tmp_ / "no_such_scene.json").string();
  const RunResult r = run({"--scene", missing, "--ticks", "1", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(r, 2));
  EXPECT_NE(r.output.find("no_such_scene.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not found"), std::string::npos) << r.output;
}

TEST_F(ServerCliTest, BadCommandLineFailsWithoutRunning) {
  for (const auto& args : std::vector<std::vector<std::string>>{{"--no-such-flag"},
                                                                {"--ticks", "many"},
                                                                {"--ticks", "-3"},
                                                                {"--status-interval", "0"},
                                                                {"--sim-backend", "tpu"}}) {
    const RunResult r = run(args, 30s);
    ASSERT_TRUE(exited_with(r, -1)) << args[0];
    EXPECT_NE(r.exit_code, 0) << args[0] << "\n" << r.output;
    EXPECT_EQ(summary_ticks(r.output), -1) << r.output;
  }
  // A name for a camera it would not run: the scene's cameras have names of their own.
  const RunResult name_only = run({"--camera-name", "stage", "--no-net", "--ticks", "1"}, 30s);
  ASSERT_TRUE(exited_with(name_only, -1));
  EXPECT_NE(name_only.exit_code, 0) << name_only.output;
  EXPECT_NE(name_only.output.find("--camera-name requires --camera"), std::string::npos)
      << name_only.output;
  EXPECT_EQ(summary_ticks(name_only.output), -1) << name_only.output;
  const RunResult help = run({"--help"}, 30s);
  ASSERT_TRUE(exited_ok(help));
  EXPECT_NE(help.output.find("--as-fast-as-possible"), std::string::npos) << help.output;
}

// A real-time run stopped by a signal: finish the tick, print the summary, exit 0, promptly.
void expect_stops_on(int sig, const fs::path& cwd) {
  ServerProcess p{{"--status-interval", "0.5"}, cwd};
  // Wait for the loop to start (loading may be slow under sanitizers), then let it run.
  ASSERT_TRUE(p.wait_for_output("running:", Clock::now() + kRunTimeout)) << "never started";
  std::this_thread::sleep_for(1500ms);
  p.send_signal(sig);
  const auto sent = Clock::now();
  const RunResult r = p.wait(10s);
  const double stop_s = std::chrono::duration<double>(Clock::now() - sent).count();
  ASSERT_TRUE(exited_ok(r));
  EXPECT_LT(stop_s, 2.5) << r.output;
  EXPECT_GT(summary_ticks(r.output), 0) << r.output;
  EXPECT_NE(r.output.find("(virtual "), std::string::npos) << "no status line\n" << r.output;
}

TEST_F(ServerCliTest, SigintStopsRealTimeRunCleanly) {
  expect_stops_on(SIGINT, tmp_);
}

TEST_F(ServerCliTest, SigtermStopsRealTimeRunCleanly) {
  expect_stops_on(SIGTERM, tmp_);
}

TEST_F(ServerCliTest, SecondsLimitEndsRealTimeRun) {
  const RunResult r = run({"--seconds", "1"});
  ASSERT_TRUE(exited_ok(r));
  EXPECT_GT(summary_ticks(r.output), 0) << r.output;
  // The loop checks the limit between ticks, so it ends within about a tick of 1 s.
  const double wall_s = summary_wall_s(r.output);
  EXPECT_GE(wall_s, 1.0) << r.output;
  EXPECT_LT(wall_s, 1.5) << r.output;
}

}  // namespace

namespace {

// The port in "listening on 127.0.0.1:PORT (tcp+udp)", or -1.
int logged_port(const std::string& output) {
  const std::string key = "listening on 127.0.0.1:";
  const size_t at = output.find(key);
  if (at == std::string::npos) return -1;
  const size_t end = output.find(" (tcp+udp)", at);
  if (end == std::string::npos) return -1;
  return std::atoi(output.substr(at + key.size(), end - at - key.size()).c_str());
}

sockaddr_in loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

bool tcp_connects(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  const sockaddr_in a = loopback(port);
  const bool ok = connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

// True when some socket holds UDP `port` on 127.0.0.1 (binding it fails with EADDRINUSE).
bool udp_port_taken(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in a = loopback(port);
  const bool taken =
      bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 && errno == EADDRINUSE;
  close(fd);
  return taken;
}

TEST_F(ServerCliTest, ListensOnTheLoggedPortForTcpAndUdp) {
  ServerProcess p{
      {"--scene", scene("corridor.json"), "--seconds", "60", "--status-interval", "0.5"}, tmp_};
  ASSERT_TRUE(p.wait_for_output("(tcp+udp)", Clock::now() + kRunTimeout)) << "never listened";
  const int port = logged_port(p.output());
  ASSERT_GT(port, 0) << p.output();
  // While it runs: TCP accepts on that port, and UDP on the same number is taken.
  EXPECT_TRUE(tcp_connects(port)) << "port " << port;
  EXPECT_TRUE(udp_port_taken(port)) << "port " << port;
  // The status line carries the network figures.
  ASSERT_TRUE(p.wait_for_output("(streaming ", Clock::now() + kRunTimeout)) << p.output();
  p.send_signal(SIGINT);
  const RunResult r = p.wait(10s);
  ASSERT_TRUE(exited_ok(r));
  EXPECT_NE(r.output.find("net: clients"), std::string::npos) << r.output;
  // Once it has exited the port is free again.
  EXPECT_FALSE(tcp_connects(port));
}

TEST_F(ServerCliTest, BusyPortExitsWith4AndSaysWhy) {
  // Hold a TCP port, then ask the server for it.
  const int holder = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a = loopback(0);
  ASSERT_EQ(bind(holder, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(listen(holder, 1), 0);
  socklen_t len = sizeof a;
  getsockname(holder, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  const RunResult r =
      run({"--port", std::to_string(port), "--ticks", "10", "--as-fast-as-possible"});
  close(holder);
  ASSERT_TRUE(exited_with(r, 4));
  EXPECT_NE(r.output.find("cannot start the network"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::to_string(port)), std::string::npos) << r.output;
  EXPECT_EQ(summary_ticks(r.output), -1) << r.output;
}

TEST_F(ServerCliTest, BadBindAddressExitsWith4) {
  const RunResult r = run({"--bind", "not-an-address", "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(r, 4));
  EXPECT_NE(r.output.find("not-an-address"), std::string::npos) << r.output;
}

TEST_F(ServerCliTest, NoNetRunsWithoutListening) {
  const RunResult r = run({"--no-net", "--ticks", "60", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_ok(r));
  EXPECT_EQ(summary_ticks(r.output), 60) << r.output;
  EXPECT_EQ(r.output.find("listening on"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// The largest "tracked N" of the status lines, or -1.
int max_tracked(const std::string& output) {
  int best = -1;
  const std::string key = "tracked ";
  for (size_t at = output.find(key); at != std::string::npos; at = output.find(key, at + 1)) {
    const int n = std::atoi(output.c_str() + at + key.size());
    best = std::max(best, n);
  }
  return best;
}

TEST_F(ServerCliTest, SyntheticCameraPeopleBecomeTrackedAgents) {
  // A short training so that tracks appear within the run: 1 s at 30 fps.
  const fs::path config = write_file(
      "vision.json", R"({"codebook": {"training_frames": 30}, "tracker": {"hits_to_confirm": 3}})");
  const RunResult r =
      run({"--scene", scene("plaza.json"), "--camera",
           "synthetic:people=6,seed=3,realtime=1,cx=20,cy=15", "--vision-config", config.string(),
           "--no-net", "--seconds", "4", "--status-interval", "0.5"});
  ASSERT_TRUE(exited_ok(r));
  // --camera without --camera-name: named as the scene's first unnamed camera would be.
  EXPECT_NE(r.output.find("vision: camera camera-0 (synthetic:"), std::string::npos) << r.output;
  EXPECT_GE(max_tracked(r.output), 2) << r.output;
}

TEST_F(ServerCliTest, BadCameraExitsWith5AndSaysWhy) {
  const RunResult bad_uri =
      run({"--camera", "nosuchscheme:x", "--no-net", "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(bad_uri, 5));
  EXPECT_NE(bad_uri.output.find("nosuchscheme"), std::string::npos) << bad_uri.output;

  // A camera without a camera file learns its size from the footage (and a missing one is
  // retried): the server runs; a size model that could never be made is refused.
  const RunResult no_calibration = run({"--camera", "file:/nonexistent/video.mp4", "--no-net",
                                        "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_ok(no_calibration)) << no_calibration.output;
  EXPECT_NE(no_calibration.output.find("learnt from the footage"), std::string::npos)
      << no_calibration.output;
  const fs::path bad_size =
      write_file("vision_bad_size.json", R"({"size_model": {"default_tilt_deg": 95}})");
  const RunResult bad_size_model =
      run({"--camera", "file:/nonexistent/video.mp4", "--vision-config", bad_size.string(),
           "--no-net", "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(bad_size_model, 5));
  EXPECT_NE(bad_size_model.output.find("/size_model"), std::string::npos) << bad_size_model.output;

  const fs::path broken = write_file("camera.json", R"({"image_size": [640, 480]})");
  const RunResult bad_file =
      run({"--camera", "synthetic:people=2", "--camera-file", broken.string(), "--no-net",
           "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(bad_file, 5));
  EXPECT_NE(bad_file.output.find("camera.json"), std::string::npos) << bad_file.output;

  // A head model that is not there: refused at start-up, naming the file.
  const fs::path no_model =
      write_file("vision_no_model.json", R"({"heads": {"model": "no-such-model.json"}})");
  const RunResult missing_model =
      run({"--camera", "synthetic:people=2", "--vision-config", no_model.string(), "--no-net",
           "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(missing_model, 5));
  EXPECT_NE(missing_model.output.find("no-such-model.json"), std::string::npos)
      << missing_model.output;

  // The same for the learned detector's network, missing or not a network.
  const fs::path no_net = write_file(
      "vision_no_net.json", R"({"detector": "cnn", "cnn": {"model": "no-such-net.onnx"}})");
  const RunResult missing_net =
      run({"--camera", "synthetic:people=2", "--vision-config", no_net.string(), "--no-net",
           "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(missing_net, 5));
  EXPECT_NE(missing_net.output.find("no-such-net.onnx"), std::string::npos) << missing_net.output;
  write_file("junk-net.onnx", "not a network");
  const fs::path junk_net = write_file("vision_junk_net.json",
                                       R"({"detector": "cnn", "cnn": {"model": "junk-net.onnx"}})");
  const RunResult bad_net =
      run({"--camera", "synthetic:people=2", "--vision-config", junk_net.string(), "--no-net",
           "--ticks", "10", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_with(bad_net, 5));
  EXPECT_NE(bad_net.output.find("junk-net.onnx"), std::string::npos) << bad_net.output;
}

TEST_F(ServerCliTest, NoVisionRunsWithoutCameras) {
  const RunResult r = run({"--no-vision", "--no-net", "--ticks", "30", "--as-fast-as-possible"});
  ASSERT_TRUE(exited_ok(r));
  EXPECT_EQ(r.output.find("vision: camera"), std::string::npos) << r.output;
}

}  // namespace
