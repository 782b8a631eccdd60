// throng-server --tuio-in: a liblo sender plays an external tracker (TUIO 1.1 /tuio/2Dcur
// bundles over loopback); its cursors become tracked agents at the floor positions the
// transform gives, which the same server's TUIO output (--tuio, received by liblo) and /metrics
// show; a cursor that leaves the alive list is no longer tracked; malformed datagrams, other
// profiles and lone messages are dropped and counted on /metrics while the good ones keep
// working. Also TUIO 2.0 output (--tuio-version 2) and people as 2Dblb (--tuio-blobs) decoded
// by liblo, and start-up errors.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>

#include <lo/lo.h>

#include <gtest/gtest.h>

#include "support/child_process.hpp"
#include "support/osc_receiver.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using throng::test::ChildProcess;
using throng::test::http_get;
using throng::test::metric_value;
using throng::test::OscDatagram;
using throng::test::OscReceiver;

constexpr auto kStart = 60s;  // loading is slow under sanitizers
const std::string kTracked = R"(throng_agents{kind="tracked"})";

// 20 × 10 m, nobody else in it; people who go unseen are removed after 0.5 s.
constexpr const char* kScene = R"({
  "name": "tuio input",
  "bounds": {"min": [0, 0], "max": [20, 10]},
  "fusion": {"ghost_timeout": 0.5},
  "tuio": {"input": {"max_cursors": 16}}
})";

struct Cursor {
  int32_t id;
  float u, v;
};

// An external tracker: liblo bundles to the server's --tuio-in port.
class Tracker {
public:
  explicit Tracker(uint16_t port)
      : port_(port), address_(lo_address_new("127.0.0.1", std::to_string(port).c_str())) {}
  ~Tracker() { lo_address_free(address_); }
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  void send(const std::vector<Cursor>& cursors, const char* profile = "/tuio/2Dcur") {
    lo_bundle b = lo_bundle_new(LO_TT_IMMEDIATE);
    const auto add = [&]() {
      lo_message m = lo_message_new();
      lo_bundle_add_message(b, profile, m);
      return m;
    };
    lo_message_add(add(), "ss", "source", "lidar@127.0.0.1");
    lo_message alive = add();
    lo_message_add_string(alive, "alive");
    for (const Cursor& c : cursors) lo_message_add_int32(alive, c.id);
    for (const Cursor& c : cursors) {
      lo_message_add(add(), "sifffff", "set", c.id, c.u, c.v, 0.0f, 0.0f, 0.0f);
    }
    lo_message_add(add(), "si", "fseq", ++fseq_);
    lo_send_bundle(address_, b);
    lo_bundle_free_recursive(b);
  }
  void send_raw(const std::vector<uint8_t>& bytes) const {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port_);
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    ::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::close(fd);
  }
  void send_message() const { lo_send(address_, "/tuio/2Dcur", "si", "fseq", 1); }

private:
  uint16_t port_;
  lo_address address_;
  int32_t fseq_ = 0;
};

class TuioInputCliTest : public ::testing::Test {
protected:
  void SetUp() override {
    tmp_ = fs::temp_directory_path() /
           ("throng_tuio_in_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(tmp_);
    scene_ = (tmp_ / "scene.json").string();
    std::ofstream(scene_) << kScene;
  }
  void TearDown() override { fs::remove_all(tmp_); }

  // Starts the server; false (with the log) when it does not come up.
  ::testing::AssertionResult start(std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "--scene",   scene_, "--no-net",  "--tuio-in", "127.0.0.1:0",       "--http", "0",
        "--threads", "1",    "--seconds", "60",        "--status-interval", "0.25"};
    args.insert(args.end(), extra.begin(), extra.end());
    server_.emplace(THRONG_SERVER_EXE, args, tmp_);
    if (!server_->wait_for_output("http listening on ", Clock::now() + kStart)) {
      return ::testing::AssertionFailure() << "no http line\n" << server_->output();
    }
    const auto in = throng::test::logged_port(server_->output(), "tuio-in: listening on ");
    const auto http = throng::test::logged_port(server_->output(), "http listening on ");
    if (!in || !http) return ::testing::AssertionFailure() << "no ports\n" << server_->output();
    in_port_ = *in;
    http_port_ = *http;
    return ::testing::AssertionSuccess();
  }
  std::string metrics() { return http_get(http_port_, "/metrics").body; }
  double metric(const std::string& series) { return metric_value(metrics(), series).value_or(-1); }
  // Sends `cursors` at 30 Hz until `done` holds for /metrics (checked every 0.25 s) or 20 s pass.
  template <class Done>
  bool send_until(Tracker& t, const std::vector<Cursor>& cursors, Done done) {
    const auto until = Clock::now() + 20s;
    auto next_check = Clock::now();
    while (Clock::now() < until) {
      t.send(cursors);
      server_->drain();
      if (Clock::now() >= next_check) {
        if (done(metrics())) return true;
        next_check = Clock::now() + 250ms;
      }
      std::this_thread::sleep_for(33ms);
    }
    return false;
  }
  std::string logs() { return server_ ? server_->output() : std::string(); }

  fs::path tmp_;
  std::string scene_;
  std::optional<ChildProcess> server_;
  uint16_t in_port_ = 0, http_port_ = 0;
};

const auto tracked_is = [](double n) {
  return [n](const std::string& text) { return metric_value(text, kTracked).value_or(-1) == n; };
};

// The newest position of each /tuio/2Dcur session id in what the receiver got.
std::map<int32_t, std::pair<float, float>> cursor_positions(const std::vector<OscDatagram>& got) {
  std::map<int32_t, std::pair<float, float>> out;
  for (const OscDatagram& d : got) {
    for (const auto& m : d.messages) {
      if (m.path == "/tuio/2Dcur" && m.s(0) == "set") out[m.i(1)] = {m.f(2), m.f(3)};
    }
  }
  return out;
}

TEST_F(TuioInputCliTest, CursorsBecomeTrackedPeopleWhereTheTransformPutsThem) {
  OscReceiver rx;
  ASSERT_TRUE(start({"--tuio", "127.0.0.1:" + std::to_string(rx.port())}));
  Tracker tracker(in_port_);
  // (0.25, 0.25) → (5, 7.5) m and (0.75, 0.5) → (15, 5) m: y flipped, the scene's 20 × 10 m.
  const std::vector<Cursor> two = {{11, 0.25f, 0.25f}, {12, 0.75f, 0.5f}};
  ASSERT_TRUE(send_until(tracker, two, tracked_is(2))) << logs() << metrics();
  // Keep them there a moment: the TUIO output (the inverse mapping) shows them in place (a set
  // goes out when a person moves, so the newest since the start is where they are).
  for (int k = 0; k < 30; ++k) {
    tracker.send(two);
    std::this_thread::sleep_for(33ms);
  }
  const auto seen = cursor_positions(rx.drain(300ms, 3s));
  ASSERT_EQ(seen.size(), 2u) << logs();
  std::vector<std::pair<float, float>> positions;
  for (const auto& [id, p] : seen) positions.push_back(p);
  std::sort(positions.begin(), positions.end());
  EXPECT_NEAR(positions[0].first, 0.25f, 0.02f);  // 0.4 m on a 20 m floor
  EXPECT_NEAR(positions[0].second, 0.25f, 0.04f);
  EXPECT_NEAR(positions[1].first, 0.75f, 0.02f);
  EXPECT_NEAR(positions[1].second, 0.5f, 0.04f);

  const std::string text = metrics();
  EXPECT_GT(metric_value(text, "throng_tuio_in_bundles_total").value_or(0), 30) << text;
  EXPECT_EQ(metric_value(text, "throng_tuio_in_sources").value_or(-1), 1) << text;
  EXPECT_EQ(metric_value(text, "throng_tuio_in_cursors").value_or(-1), 2) << text;
  EXPECT_GT(metric_value(text, "throng_tuio_datagrams_total").value_or(0), 0) << text;
  EXPECT_GT(metric_value(text, "throng_tuio_bytes_total").value_or(0), 0) << text;
  EXPECT_EQ(metric_value(text, R"(throng_tuio_send_errors_total{reason="refused"})"), 0) << text;

  // Cursor 12 leaves the alive list: one tracked person is left once its ghost times out.
  ASSERT_TRUE(send_until(tracker, {two[0]}, tracked_is(1))) << logs() << metrics();
  // And the tracker goes quiet: nobody is tracked a little later.
  const auto until = Clock::now() + 20s;
  while (metric(kTracked) != 0 && Clock::now() < until) std::this_thread::sleep_for(200ms);
  EXPECT_EQ(metric(kTracked), 0) << metrics();
  server_->send_signal(SIGINT);
  const auto r = server_->wait(30s);
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tuio-in: datagrams "), std::string::npos) << r.output;
}

TEST_F(TuioInputCliTest, BadDatagramsAreCountedAndTheGoodOnesStillWork) {
  ASSERT_TRUE(start({}));
  Tracker tracker(in_port_);
  tracker.send_raw({1, 2, 3});                       // not OSC at all
  tracker.send_raw(std::vector<uint8_t>(64, 0xff));  // nor this
  tracker.send({{1, 0.5f, 0.5f}}, "/tuio/2Dobj");    // another profile
  tracker.send_message();                            // a lone message
  const auto drops = [](const char* reason) {
    return std::string(R"(throng_tuio_in_drops_total{reason=")") + reason + "\"}";
  };
  const auto counted = [&](const std::string& text) {
    return metric_value(text, drops("malformed")).value_or(0) == 2 &&
           metric_value(text, drops("unknown_profile")).value_or(0) == 1 &&
           metric_value(text, drops("not_bundle")).value_or(0) == 1 &&
           metric_value(text, kTracked).value_or(-1) == 1;
  };
  ASSERT_TRUE(send_until(tracker, {{5, 0.5f, 0.5f}}, counted)) << logs() << metrics();
  EXPECT_EQ(metric(drops("fseq")), 0);
  server_->send_signal(SIGINT);
  const auto r = server_->wait(30s);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("malformed 2"), std::string::npos) << r.output;
}

TEST_F(TuioInputCliTest, SendsTuio2ThatLibloDecodes) {
  OscReceiver rx;
  ASSERT_TRUE(start({"--tuio", "127.0.0.1:" + std::to_string(rx.port()), "--tuio-version", "2"}));
  EXPECT_NE(logs().find("sending TUIO 2.0"), std::string::npos) << logs();
  Tracker tracker(in_port_);
  ASSERT_TRUE(send_until(tracker, {{3, 0.5f, 0.5f}}, tracked_is(1))) << logs();
  // Long enough for a frame after the first (the alive resend, once a second, at the latest).
  for (int k = 0; k < 45; ++k) {
    tracker.send({{3, 0.5f, 0.5f}});
    std::this_thread::sleep_for(33ms);
  }
  const auto got = rx.drain(1200ms, 5s);
  server_->send_signal(SIGINT);
  (void)server_->wait(30s);
  size_t frames = 0, pointers = 0;
  int32_t last_frame = 0;
  std::pair<float, float> newest{-1, -1};  // the person's latest position
  for (const OscDatagram& d : got) {
    ASSERT_TRUE(d.decoded);
    if (!d.bundle) continue;  // show events
    ASSERT_GE(d.messages.size(), 2u);
    EXPECT_EQ(d.messages.front().path, "/tuio2/frm");
    EXPECT_EQ(d.messages.front().types, "itis");
    const auto& frm = d.messages.front();
    EXPECT_GT(frm.i(0), last_frame);  // frame ids go up
    last_frame = frm.i(0);
    EXPECT_EQ(frm.i(2), (2000 << 16) | 1000);  // the floor in centimetres
    EXPECT_EQ(frm.s(3), "throng-crowd:0@127.0.0.1");
    EXPECT_EQ(d.messages.back().path, "/tuio2/alv");
    ++frames;
    for (const auto& m : d.messages) {
      if (m.path != "/tuio2/ptr") continue;
      EXPECT_EQ(m.types, "iiifffffffffff");
      newest = {m.f(3), m.f(4)};
      ++pointers;
    }
  }
  EXPECT_GE(frames, 2u);  // a person standing still: the first frame, then once a second
  EXPECT_GT(pointers, 0u);
  EXPECT_NEAR(newest.first, 0.5f, 0.03f);
  EXPECT_NEAR(newest.second, 0.5f, 0.05f);
}

TEST_F(TuioInputCliTest, PeopleAsBlobsCarryTheirSize) {
  OscReceiver rx;
  ASSERT_TRUE(start({"--tuio", "127.0.0.1:" + std::to_string(rx.port()), "--tuio-blobs"}));
  EXPECT_NE(logs().find("people as /tuio/2Dblb"), std::string::npos) << logs();
  Tracker tracker(in_port_);
  ASSERT_TRUE(send_until(tracker, {{4, 0.5f, 0.5f}}, tracked_is(1))) << logs();
  const auto got = rx.drain(300ms, 3s);
  server_->send_signal(SIGINT);
  (void)server_->wait(30s);
  size_t sets = 0;
  for (const OscDatagram& d : got) {
    ASSERT_TRUE(d.decoded);
    for (const auto& m : d.messages) {
      if (m.path == "/tuio/2Dcur") ADD_FAILURE() << "a cursor, not a blob";
      if (m.path != "/tuio/2Dblb" || m.s(0) != "set") continue;
      ASSERT_EQ(m.types, "sifffffffffff");
      EXPECT_FLOAT_EQ(m.f(5), 0.6f / 20.0f);  // the default tracked radius, 0.3 m, over 20 m
      EXPECT_FLOAT_EQ(m.f(6), 0.6f / 10.0f);
      ++sets;
    }
  }
  EXPECT_GT(sets, 0u);
}

TEST_F(TuioInputCliTest, BadInputSettingsStopTheStart) {
  ChildProcess bad_address(THRONG_SERVER_EXE,
                           {"--scene", scene_, "--no-net", "--ticks", "5", "--tuio-in", "x:y:z"},
                           tmp_);
  auto r = bad_address.wait(60s);
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("cannot start tuio input"), std::string::npos) << r.output;

  std::ofstream(scene_) << R"({"name": "x", "bounds": {"min": [0, 0], "max": [20, 10]},
    "tuio": {"input": {"homography": [1, 2, 3, 2, 4, 6, 0, 0, 1]}}})";
  ChildProcess singular(THRONG_SERVER_EXE, {"--scene", scene_, "--no-net", "--ticks", "5"}, tmp_);
  r = singular.wait(60s);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("tuio/input/homography"), std::string::npos) << r.output;
}

}  // namespace
