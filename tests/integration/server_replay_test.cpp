// throng-server --record / --replay as processes: a session with a camera (tracks), and one
// with an operator and a player over the network, replay tick for tick with every state hash
// equal, whatever the thread count; trajectories of the session and of its replay are the same
// bytes; a recording whose hash differs at one tick, a damaged one and a cut-off one exit 6
// and say where; --record into a missing directory fails before the first tick.
// Every child runs in a per-test temp dir, on loopback and ephemeral ports, under a deadline.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "integration/net_server_raw_client.hpp"
#include "support/child_process.hpp"
#include "throng/net/world_bridge.hpp"
#include "throng/record/recording.hpp"
#include "throng/scene/scene_loader.hpp"

namespace {

namespace fs = std::filesystem;
using throng::test::ChildProcess;
using throng::test::ChildResult;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const fs::path kSourceDir{THRONG_SOURCE_DIR};
constexpr auto kTimeout = 60s;  // only a hang reaches it

std::string plaza() {
  return (kSourceDir / "content" / "scenes" / "plaza.json").string();
}

::testing::AssertionResult exited_with(const ChildResult& r, int code) {
  if (r.timed_out) return ::testing::AssertionFailure() << "timed out, killed\n" << r.output;
  if (!r.exited) {
    return ::testing::AssertionFailure() << "killed by signal " << r.term_signal << "\n"
                                         << r.output;
  }
  if (r.exit_code != code) {
    return ::testing::AssertionFailure()
           << "exit code " << r.exit_code << ", expected " << code << "\n"
           << r.output;
  }
  return ::testing::AssertionSuccess();
}

// The number after `key` in the output, or -1.
long number_after(const std::string& output, const std::string& key) {
  const size_t at = output.find(key);
  if (at == std::string::npos) return -1;
  return std::strtol(output.c_str() + at + key.size(), nullptr, 10);
}

std::vector<uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

uint32_t le32(const std::vector<uint8_t>& b, size_t at) {
  return static_cast<uint32_t>(b[at]) | static_cast<uint32_t>(b[at + 1]) << 8 |
         static_cast<uint32_t>(b[at + 2]) << 16 | static_cast<uint32_t>(b[at + 3]) << 24;
}

// CRC-32 (IEEE) as the recording writes it after each tick body (server/record).
uint32_t crc32(const uint8_t* p, size_t n) {
  uint32_t crc = 0xffffffffu;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// Where each tick record's body starts and how long it is (the format of recording.hpp).
struct TickSpan {
  size_t body = 0;
  uint32_t length = 0;
};
std::vector<TickSpan> tick_spans(const std::vector<uint8_t>& b) {
  size_t at = 8 + 2 + 2;
  at += 2 + (b[at] | b[at + 1] << 8);  // scene source
  at += 4 + le32(b, at);               // scene JSON
  std::vector<TickSpan> out;
  while (at + 5 <= b.size() && b[at] == 1) {
    const uint32_t n = le32(b, at + 1);
    out.push_back({at + 5, n});
    at += 5 + n + 4;
  }
  return out;
}

class ServerReplayTest : public ::testing::Test {
protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "throng-replay-test-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    tmp_ = pattern;
    // A short codebook training (1 s at 30 fps) so that tracks appear within seconds.
    std::ofstream(tmp_ / "vision.json")
        << R"({"codebook": {"training_frames": 30}, "tracker": {"hits_to_confirm": 3}})";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }

  ChildResult run(std::vector<std::string> args) {
    ChildProcess p(THRONG_SERVER_EXE, args, tmp_);
    return p.wait(kTimeout);
  }
  ChildResult replay(const fs::path& rec, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"--replay", rec.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  }

  // A real-time session on plaza with the synthetic camera: its people become tracked agents,
  // so the recording holds track sets (fresh and repeated) as well as the world's hashes.
  ChildResult record_camera_session(const fs::path& rec, const fs::path& trajectories) {
    return run({"--scene", plaza(), "--camera", "synthetic:people=6,seed=3,realtime=1,cx=20,cy=15",
                "--vision-config", (tmp_ / "vision.json").string(), "--no-net", "--seconds", "3.5",
                "--record", rec.string(), "--trajectories", trajectories.string(),
                "--trajectory-interval", "3", "--threads", "2"});
  }
  // Fast and camera-less: for the tests about damaged files.
  ChildResult record_quick(const fs::path& rec) {
    return run({"--scene", plaza(), "--camera", "none", "--no-net", "--ticks", "120",
                "--as-fast-as-possible", "--record", rec.string()});
  }

  fs::path tmp_;
};

TEST_F(ServerReplayTest, CameraSessionReplaysWithOneAndTwoThreadsAndSameTrajectories) {
  const fs::path rec = tmp_ / "session.rec";
  const ChildResult session = record_camera_session(rec, tmp_ / "session.csv");
  ASSERT_TRUE(exited_with(session, 0));
  const long ticks = number_after(session.output, "recorded ");
  ASSERT_GT(ticks, 60) << session.output;
  // The camera's people were in the session (else this would test an empty plaza only).
  ASSERT_GE(number_after(session.output, "appeared "), 1) << session.output;

  const ChildResult one =
      replay(rec, {"--threads", "1", "--trajectories", (tmp_ / "replay1.csv").string(),
                   "--trajectory-interval", "3"});
  ASSERT_TRUE(exited_with(one, 0));
  const std::string equal = "replay: " + std::to_string(ticks) +
                            " ticks reproduced, every state "
                            "hash equal";
  EXPECT_NE(one.output.find(equal), std::string::npos) << one.output;
  EXPECT_NE(one.output.find(", 1 threads"), std::string::npos) << one.output;

  const ChildResult two =
      replay(rec, {"--threads", "2", "--trajectories", (tmp_ / "replay2.csv").string(),
                   "--trajectory-interval", "3"});
  ASSERT_TRUE(exited_with(two, 0));
  EXPECT_NE(two.output.find(equal), std::string::npos) << two.output;

  const auto original = read_bytes(tmp_ / "session.csv");
  ASSERT_GT(original.size(), 1000u);
  EXPECT_TRUE(original == read_bytes(tmp_ / "replay1.csv"))
      << "trajectories of the replay (1 thread) differ from the session's";
  EXPECT_TRUE(original == read_bytes(tmp_ / "replay2.csv"))
      << "trajectories of the replay (2 threads) differ from the session's";
  // Real people are in the trajectories too, not only the virtual crowd.
  const std::string csv(original.begin(), original.end());
  EXPECT_NE(csv.find(",tracked,"), std::string::npos) << csv.substr(0, 400);
}

TEST_F(ServerReplayTest, ChangedStateHashDivergesAtThatTick) {
  const fs::path rec = tmp_ / "quick.rec";
  ASSERT_TRUE(exited_with(record_quick(rec), 0));
  auto bytes = read_bytes(rec);
  const auto spans = tick_spans(bytes);
  ASSERT_EQ(spans.size(), 120u);
  // What a build with a non-deterministic simulator would leave: a well-formed record whose
  // hash is not the replay's (so the checksum is made to match again).
  const TickSpan t = spans[57];
  bytes[t.body + t.length - 3] ^= 0x10;  // a byte of the u64 state hash, the body's last field
  const uint32_t crc = crc32(&bytes[t.body], t.length);
  for (int k = 0; k < 4; ++k) bytes[t.body + t.length + k] = static_cast<uint8_t>(crc >> (8 * k));
  write_bytes(rec, bytes);

  const ChildResult r = replay(rec);
  ASSERT_TRUE(exited_with(r, 6));
  EXPECT_NE(r.output.find("replay diverged at tick 57"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("every state hash equal"), std::string::npos) << r.output;
}

TEST_F(ServerReplayTest, DamagedOrCutRecordingExits6AndSaysWhy) {
  const fs::path rec = tmp_ / "quick.rec";
  ASSERT_TRUE(exited_with(record_quick(rec), 0));
  const auto bytes = read_bytes(rec);
  const auto spans = tick_spans(bytes);
  ASSERT_EQ(spans.size(), 120u);

  auto damaged = bytes;
  damaged[spans[40].body + 3] ^= 0x01;  // the tick index: a different record, not a hash
  write_bytes(tmp_ / "damaged.rec", damaged);
  const ChildResult d = replay(tmp_ / "damaged.rec");
  ASSERT_TRUE(exited_with(d, 6));
  EXPECT_NE(d.output.find("damaged"), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("damaged.rec"), std::string::npos) << d.output;

  // Cut in the middle of tick 80's body: ticks 0..79 replay, then the error.
  write_bytes(
      tmp_ / "cut.rec",
      std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(spans[80].body + 5)));
  const ChildResult c = replay(tmp_ / "cut.rec");
  ASSERT_TRUE(exited_with(c, 6));
  EXPECT_NE(c.output.find("truncated"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("cut.rec"), std::string::npos) << c.output;
  EXPECT_EQ(c.output.find("every state hash equal"), std::string::npos) << c.output;

  // Every tick there, the end record missing: a session that was killed.
  write_bytes(tmp_ / "noend.rec", std::vector<uint8_t>(bytes.begin(), bytes.end() - (1 + 8 + 8)));
  const ChildResult e = replay(tmp_ / "noend.rec");
  ASSERT_TRUE(exited_with(e, 6));
  EXPECT_NE(e.output.find("cut off"), std::string::npos) << e.output;

  write_bytes(tmp_ / "empty.rec", {});
  const ChildResult z = replay(tmp_ / "empty.rec");
  ASSERT_TRUE(exited_with(z, 6));
  EXPECT_NE(z.output.find("not a Throng recording"), std::string::npos) << z.output;

  const ChildResult missing = replay(tmp_ / "absent.rec");
  ASSERT_TRUE(exited_with(missing, 6));
  EXPECT_NE(missing.output.find("absent.rec"), std::string::npos) << missing.output;
}

TEST_F(ServerReplayTest, RecordIntoMissingDirectoryFailsBeforeRunning) {
  const fs::path rec = tmp_ / "no" / "such" / "dir" / "x.rec";
  const ChildResult r = run({"--scene", plaza(), "--camera", "none", "--no-net", "--ticks", "30",
                             "--as-fast-as-possible", "--record", rec.string()});
  ASSERT_TRUE(r.exited && !r.timed_out) << r.output;
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(rec.string()), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("summary: ticks"), std::string::npos) << "it ran:\n" << r.output;
  EXPECT_FALSE(fs::exists(rec));
}

// The whole network path: an operator's commands and a player's join and inputs, as the server
// took them from its sockets, are in the recording and replay to the same hashes.
TEST_F(ServerReplayTest, OperatorAndPlayerSessionReplays) {
  namespace protocol = throng::protocol;
  const fs::path rec = tmp_ / "net.rec";
  ChildProcess server(THRONG_SERVER_EXE,
                      {"--scene", plaza(), "--camera", "none", "--port", "0", "--operator-secret",
                       "X", "--record", rec.string(), "--threads", "2", "--seconds", "30"},
                      tmp_);
  ASSERT_TRUE(server.wait_for_output("(tcp+udp)", Clock::now() + 20s)) << server.output();
  const auto port = throng::test::logged_port(server.output(), "listening on ", "(tcp+udp)");
  ASSERT_TRUE(port) << server.output();

  auto scene = throng::scene::load_scene_file(plaza());
  ASSERT_TRUE(scene) << scene.error().message;
  const auto q = throng::net::quantization_for(*scene);

  throng::test::RawClient player(*port, q);
  ASSERT_TRUE(player.hello(protocol::Role::Player).welcome) << server.output();
  ASSERT_TRUE(player.handshake());
  for (int k = 0; k < 30; ++k) {  // half a second of steering east, then north-west
    protocol::ClientUpdate u;
    u.input = protocol::ClientInput{static_cast<int16_t>(k < 15 ? 30000 : -20000),
                                    static_cast<int16_t>(k < 15 ? 0 : 20000), 0};
    player.send(player.client_update(u));
    while (player.pump(0ms)) {
    }
    std::this_thread::sleep_for(16ms);
  }

  throng::test::RawClient op(*port, q);
  ASSERT_TRUE(op.hello(protocol::Role::Operator, "X").welcome) << server.output();
  const auto command = [&](uint32_t id, protocol::OperatorOp what, int32_t arg, float x, float y,
                           std::string text, float radius, float value, bool ok = true) {
    protocol::OperatorCommand c;
    c.request_id = id;
    c.op = what;
    c.arg = arg;
    c.x = x;
    c.y = y;
    c.text = std::move(text);
    c.radius = radius;
    c.value = value;
    EXPECT_TRUE(op.tcp.send(c));
    const auto result = op.tcp.wait_for<protocol::OperatorResult>(5000ms);
    EXPECT_TRUE(result) << "no result for request " << id;
    if (result) {
      EXPECT_EQ(result->request_id, id);
      EXPECT_EQ(result->ok, ok) << result->message;
    }
  };
  command(1, protocol::OperatorOp::SpawnAgents, 25, 20.f, 15.f, "", 3.f, 0.f);
  command(2, protocol::OperatorOp::SetForceParam, 0, 0.f, 0.f, "tau", 0.f, 0.4f);
  command(3, protocol::OperatorOp::SetMode, 0, 0.f, 0.f, "herding", 0.f, 0.f);
  // The cameras' command (there are none: refused) is recorded too, and replays to the same
  // hashes: it never touches the world.
  command(4, protocol::OperatorOp::RelearnBackground, 0, 0.f, 0.f, "", 0.f, 0.f, false);
  std::this_thread::sleep_for(300ms);  // a few ticks of herding
  server.send_signal(SIGINT);
  const ChildResult session = server.wait(kTimeout);
  ASSERT_TRUE(exited_with(session, 0));
  const long ticks = number_after(session.output, "recorded ");
  ASSERT_GT(ticks, 10) << session.output;

  // What the recording holds: the player's join and inputs, the four operator commands.
  auto player_file = throng::record::Player::open(rec.string());
  ASSERT_TRUE(player_file) << player_file.error().message;
  std::set<int> ops;
  int joined = 0, inputs = 0;
  while (auto r = (*player_file)->next()) {
    for (const auto& c : r->inputs.commands) {
      if (std::holds_alternative<throng::net::PlayerJoined>(c)) ++joined;
      if (std::holds_alternative<throng::net::PlayerInput>(c)) ++inputs;
      if (const auto* o = std::get_if<throng::net::OperatorRequest>(&c)) {
        ops.insert(static_cast<int>(o->command.op));
      }
    }
  }
  ASSERT_TRUE((*player_file)->ended()) << (*player_file)->error();
  EXPECT_EQ(joined, 1);
  EXPECT_GE(inputs, 1);
  EXPECT_EQ(ops, (std::set<int>{static_cast<int>(protocol::OperatorOp::SpawnAgents),
                                static_cast<int>(protocol::OperatorOp::SetForceParam),
                                static_cast<int>(protocol::OperatorOp::SetMode),
                                static_cast<int>(protocol::OperatorOp::RelearnBackground)}));

  const ChildResult r = replay(rec, {"--threads", "1"});
  ASSERT_TRUE(exited_with(r, 0));
  EXPECT_NE(r.output.find("replay: " + std::to_string(ticks) +
                          " ticks reproduced, every state hash equal"),
            std::string::npos)
      << r.output;
}

}  // namespace
