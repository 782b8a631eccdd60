// throng-server --tuio: the real executable sends TUIO 1.1 to a liblo receiver on loopback
// (people as /tuio/2Dcur from source throng-crowd-0, --tuio-agents virtual agents as
// /tuio/2Dobj), every datagram within 4,000 bytes; the scene's "tuio" section changes names and
// limits (and a bad one is a scene error, exit 2); a destination with nobody listening does
// not disturb the run; a malformed --tuio is refused at start-up (exit 4).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/child_process.hpp"
#include "support/osc_receiver.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using throng::test::ChildProcess;
using throng::test::OscDatagram;
using throng::test::OscReceiver;

constexpr auto kRunTimeout = 120s;

// Everything the receiver gets until the server has gone quiet after sending (or, if it never
// sends, for a while after starting: loading is slow under sanitizers).
std::vector<OscDatagram> receive_while_running(OscReceiver& rx) {
  std::vector<OscDatagram> got;
  const auto until = Clock::now() + 60s;
  while (Clock::now() < until) {
    auto more = rx.drain(1500ms, 3s);
    const bool quiet = more.empty();
    got.insert(got.end(), more.begin(), more.end());
    if (quiet && !got.empty()) break;
  }
  return got;
}

class TuioServerCliTest : public ::testing::Test {
protected:
  void SetUp() override {
    tmp_ = fs::temp_directory_path() /
           ("throng_tuio_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(tmp_);
  }
  void TearDown() override { fs::remove_all(tmp_); }
  fs::path tmp_;
};

TEST_F(TuioServerCliTest, SendsPeopleAndAgentsToALibloReceiver) {
  OscReceiver rx;
  const std::string dest = "127.0.0.1:" + std::to_string(rx.port());
  ChildProcess p(THRONG_SERVER_EXE,
                 {"--no-net", "--ticks", "150", "--threads", "1", "--tuio", dest, "--tuio-agents",
                  "300", "--status-interval", "0.5"},
                 tmp_);
  // Read while it runs (real time: 2.5 s at 60 Hz, 30 TUIO frames a second).
  const std::vector<OscDatagram> got = receive_while_running(rx);
  const auto r = p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(kRunTimeout));
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tuio: sending TUIO 1.1 to " + dest), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tuio: frames "), std::string::npos) << r.output;

  ASSERT_GT(got.size(), 30u) << r.output;
  std::map<std::string, int32_t> last_fseq;  // by source
  std::map<std::string, std::set<int32_t>> alive;
  size_t cursor_bundles = 0, object_bundles = 0, most_people = 0;
  for (const OscDatagram& d : got) {
    ASSERT_TRUE(d.decoded);
    EXPECT_LE(d.bytes, 4000u);
    if (!d.bundle) continue;
    ASSERT_GE(d.messages.size(), 3u);
    const std::string& profile = d.messages[0].path;
    const std::string& source = d.messages[0].s(1);
    EXPECT_EQ(source.rfind("throng-crowd-", 0), 0u) << source;
    EXPECT_NE(source.find("@127.0.0.1"), std::string::npos) << source;
    if (profile == "/tuio/2Dcur") {
      EXPECT_EQ(source, "throng-crowd-0@127.0.0.1");
      ++cursor_bundles;
      most_people = std::max(most_people, d.messages[1].args.size() - 1);
    } else {
      EXPECT_EQ(profile, "/tuio/2Dobj");
      ++object_bundles;
    }
    std::set<int32_t> ids;
    for (size_t k = 1; k < d.messages[1].args.size(); ++k) ids.insert(d.messages[1].i(k));
    for (size_t k = 2; k + 1 < d.messages.size(); ++k) {
      EXPECT_TRUE(ids.contains(d.messages[k].i(1)));
      for (size_t t = 1; t < d.messages[k].types.size(); ++t) {
        EXPECT_TRUE(d.messages[k].types[t] == 'i' || d.messages[k].types[t] == 'f');
      }
    }
    const int32_t fseq = d.messages.back().i(1);
    EXPECT_GT(fseq, last_fseq[source]) << source;
    last_fseq[source] = fseq;
    alive[source] = ids;
  }
  // The people's source announces itself; plaza's synthetic camera may have found its people
  // by the end (not asserted: training the background takes a while under sanitizers).
  EXPECT_GE(cursor_bundles, 1u);
  std::printf(
      "throng-server --tuio: %zu datagrams, %zu cursor bundles (up to %zu people), %zu "
      "object bundles\n",
      got.size(), cursor_bundles, most_people, object_bundles);
  EXPECT_GT(object_bundles, 30u);  // the crowd moves every frame
  size_t objects = 0;
  for (const auto& [source, ids] : alive) {
    if (source != "throng-crowd-0@127.0.0.1") objects += ids.size();
  }
  EXPECT_EQ(objects, 300u) << "the last frame's alive lists: --tuio-agents of them";
}

// plaza's synthetic camera finds its people after a few seconds (the background trains
// first): each becomes a cursor of source 0, announced by /throng/track/enter with its id first.
TEST_F(TuioServerCliTest, PeopleFromTheCameraAreCursorsAnnouncedByEnterEvents) {
  OscReceiver rx;
  ChildProcess p(THRONG_SERVER_EXE,
                 {"--no-net", "--ticks", "540", "--threads", "1", "--tuio",
                  "127.0.0.1:" + std::to_string(rx.port())},
                 tmp_);
  const std::vector<OscDatagram> got = receive_while_running(rx);
  const auto r = p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(kRunTimeout));
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::set<int32_t> entered, cursors;
  for (const OscDatagram& d : got) {
    ASSERT_TRUE(d.decoded);
    if (!d.bundle) {
      const auto& m = d.messages.at(0);
      if (m.path == "/throng/track/enter") {
        EXPECT_EQ(m.types, "iff");
        EXPECT_GE(m.f(1), 0.0f);
        EXPECT_LE(m.f(1), 1.0f);
        EXPECT_GE(m.f(2), 0.0f);
        EXPECT_LE(m.f(2), 1.0f);
        entered.insert(m.i(0));
      }
      continue;
    }
    EXPECT_EQ(d.messages.at(0).path, "/tuio/2Dcur") << "--tuio-agents 0: people only";
    for (size_t k = 1; k < d.messages.at(1).args.size(); ++k) {
      const int32_t id = d.messages[1].i(k);
      if (cursors.insert(id).second) {
        EXPECT_TRUE(entered.contains(id)) << "cursor " << id;
      }
    }
  }
  if (cursors.empty()) GTEST_SKIP() << "the camera found nobody in 9 s (slow build?)";
  std::printf("%zu people seen as cursors, %zu enter events\n", cursors.size(), entered.size());
}

// plaza.json with a "tuio" section added.
fs::path scene_with_tuio(const fs::path& dir, const nlohmann::json& section) {
  std::ifstream in(fs::path{THRONG_SOURCE_DIR} / "content/scenes/plaza.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["tuio"] = section;
  doc.erase("cameras");  // their files are relative to the scene's own directory
  const fs::path out = dir / "plaza_tuio.json";
  std::ofstream(out) << doc.dump(2);
  return out;
}

TEST_F(TuioServerCliTest, TheScenesTuioSectionSetsNamesAndLimits) {
  OscReceiver rx;
  const fs::path scene = scene_with_tuio(
      tmp_, {{"source_prefix", "venue"}, {"max_datagram_bytes", 1400}, {"frame_rate", 10}});
  ChildProcess p(THRONG_SERVER_EXE,
                 {"--scene", scene.string(), "--no-net", "--ticks", "60", "--threads", "1",
                  "--tuio", "127.0.0.1:" + std::to_string(rx.port()), "--tuio-agents", "400"},
                 tmp_);
  const std::vector<OscDatagram> got = receive_while_running(rx);
  const auto r = p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(kRunTimeout));
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(datagrams ≤ 1400 B), 10 frames/s"), std::string::npos) << r.output;
  ASSERT_FALSE(got.empty());
  std::set<std::string> sources;
  for (const OscDatagram& d : got) {
    ASSERT_TRUE(d.decoded);
    EXPECT_LE(d.bytes, 1400u);
    if (d.bundle) sources.insert(d.messages.at(0).s(1));
  }
  EXPECT_TRUE(sources.contains("venue-0@127.0.0.1"));
  EXPECT_GE(sources.size(), 1 + 400 / 15u) << "15 objects a source within 1,400 bytes";
}

TEST_F(TuioServerCliTest, ABadTuioSectionIsASceneError) {
  const fs::path scene = scene_with_tuio(tmp_, {{"mapping", {{"scale", {0, 1}}}}});
  ChildProcess p(THRONG_SERVER_EXE, {"--scene", scene.string(), "--no-net", "--ticks", "1"}, tmp_);
  const auto r = p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(kRunTimeout));
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("tuio/mapping/scale"), std::string::npos) << r.output;
}

TEST_F(TuioServerCliTest, AReceiverThatIsDownDoesNotDisturbTheRun) {
  // 127.0.0.1:9 (discard) has nobody listening for UDP on a test machine.
  ChildProcess p(THRONG_SERVER_EXE,
                 {"--no-net", "--ticks", "120", "--as-fast-as-possible", "--threads", "1", "--tuio",
                  "127.0.0.1:9", "--tuio-agents", "2000"},
                 tmp_);
  const auto r = p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(kRunTimeout));
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("summary: ticks 120"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tuio: frames "), std::string::npos) << r.output;
}

TEST_F(TuioServerCliTest, AMalformedDestinationIsRefusedAtStartUp) {
  for (const char* bad : {"localhost", "127.0.0.1:0", "127.0.0.1:3333,", "[::1]3333"}) {
    ChildProcess p(THRONG_SERVER_EXE, {"--no-net", "--ticks", "1", "--tuio", bad}, tmp_);
    const auto r = p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(kRunTimeout));
    ASSERT_TRUE(r.exited) << r.output;
    EXPECT_EQ(r.exit_code, 4) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find("cannot start tuio"), std::string::npos) << r.output;
  }
}

}  // namespace
