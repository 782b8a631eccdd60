// throng-server's TUIO link (server/app/tuio_runtime.hpp): the scene's "tuio" section (every
// key, unknown keys and bad values with their JSON path), and the director's events as show
// control OSC on a TUIO frame, received by liblo on loopback.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/osc_receiver.hpp"
#include "throng/game/director.hpp"
#include "throng/scene/scene_loader.hpp"
#include "tuio_input.hpp"
#include "tuio_runtime.hpp"

namespace {

using namespace std::chrono_literals;
using throng::app::read_tuio_section;
using throng::app::TuioOptions;

TEST(TuioSection, EveryKeyIsRead) {
  TuioOptions o;
  const auto st = read_tuio_section(R"({"name": "x", "tuio": {
      "frame_rate": 20, "alive_interval": 0.5, "max_datagram_bytes": 1200,
      "source_prefix": "venue_A",
      "mapping": {"flip_y": false, "offset": [0.1, 0.2], "scale": [0.5, 2], "clamp": false},
      "objects": {"followers": false, "leaders": true, "teams": [0, 3], "region": [1, 2, 3, 4]},
      "pacing": {"window": 0.02, "burst_bytes": 9000}}})",
                                    o);
  ASSERT_TRUE(st.ok()) << st.message;
  const auto& e = o.sender.encoder;
  EXPECT_EQ(o.frame_rate_hz, 20.0);
  EXPECT_EQ(e.alive_interval_s, 0.5);
  EXPECT_EQ(o.max_datagram_bytes, 1200u);
  EXPECT_EQ(e.source_prefix, "venue_A");
  EXPECT_FALSE(e.mapping.flip_y);
  EXPECT_FALSE(e.mapping.clamp);
  EXPECT_FLOAT_EQ(e.mapping.offset_x, 0.1f);
  EXPECT_FLOAT_EQ(e.mapping.offset_y, 0.2f);
  EXPECT_FLOAT_EQ(e.mapping.scale_x, 0.5f);
  EXPECT_FLOAT_EQ(e.mapping.scale_y, 2.0f);
  EXPECT_FALSE(e.objects.followers);
  EXPECT_TRUE(e.objects.leaders);
  EXPECT_EQ(e.objects.teams, (std::vector<uint8_t>{0, 3}));
  ASSERT_TRUE(e.objects.region.has_value());
  EXPECT_FLOAT_EQ(e.objects.region->max_y, 4.0f);
  EXPECT_EQ(o.sender.pacing.window_s, 0.02);
  EXPECT_EQ(o.sender.pacing.burst_bytes, 9000u);

  TuioOptions none;
  EXPECT_TRUE(read_tuio_section(R"({"name": "no section"})", none).ok());
  EXPECT_EQ(none.frame_rate_hz, 30.0);
}

TEST(TuioSection, BadKeysAndValuesNameTheirPath) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"tuio": 3})", "tuio: expected an object"},
      {R"({"tuio": {"rate": 30}})", "tuio/rate: unknown key"},
      {R"({"tuio": {"frame_rate": 0}})", "tuio/frame_rate"},
      {R"({"tuio": {"frame_rate": "30"}})", "tuio/frame_rate"},
      {R"({"tuio": {"max_datagram_bytes": 100}})", "tuio/max_datagram_bytes"},
      {R"({"tuio": {"max_datagram_bytes": -1}})", "tuio/max_datagram_bytes"},
      {R"({"tuio": {"source_prefix": "a b"}})", "tuio/source_prefix"},
      {R"({"tuio": {"mapping": {"scale": [0, 1]}}})", "tuio/mapping/scale"},
      {R"({"tuio": {"mapping": {"offset": [1]}}})", "tuio/mapping/offset"},
      {R"({"tuio": {"mapping": {"offset": [1e300, 0]}}})", "tuio/mapping/offset"},  // no float
      {R"({"tuio": {"objects": {"region": [0, 0, 1e39, 1]}}})", "tuio/objects/region"},
      {R"({"tuio": {"mapping": {"flip": true}}})", "tuio/mapping/flip: unknown key"},
      {R"({"tuio": {"objects": {"teams": [256]}}})", "tuio/objects/teams"},
      {R"({"tuio": {"objects": {"region": [5, 0, 1, 1]}}})", "tuio/objects/region"},
      {R"({"tuio": {"pacing": {"burst_bytes": 10}}})", "tuio/pacing/burst_bytes"},
  };
  for (const auto& [text, expected] : cases) {
    TuioOptions o;
    const auto st = read_tuio_section(text, o);
    ASSERT_FALSE(st.ok()) << text;
    EXPECT_NE(st.message.find(expected), std::string::npos) << text << " → " << st.message;
  }
}

TEST(TuioSection, VersionPeopleAndInput) {
  TuioOptions o;
  auto st = read_tuio_section(R"({"tuio": {"version": 2, "people": "blobs", "input": {
      "listen": "0.0.0.0:3333", "origin": [1, 2], "size": [10, -5], "rotation": 90,
      "flip_y": false, "max_sources": 3, "max_cursors": 40}}})",
                              o);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(o.sender.encoder.version, 2);
  EXPECT_TRUE(o.sender.encoder.people_as_blobs);
  const auto& in = o.input;
  EXPECT_EQ(in.listen, "0.0.0.0:3333");
  ASSERT_TRUE(in.origin && in.size);
  EXPECT_EQ((*in.origin)[1], 2.0);
  EXPECT_EQ((*in.size)[1], -5.0);  // a negative size mirrors: allowed
  EXPECT_EQ(in.rotation_deg, 90.0);
  EXPECT_FALSE(in.flip_y);
  EXPECT_EQ(in.max_sources, 3u);
  EXPECT_EQ(in.max_cursors, 40u);

  // --tuio-in (already in the options) wins over the section's listen.
  TuioOptions flag;
  flag.input.listen = "127.0.0.1:0";
  ASSERT_TRUE(read_tuio_section(R"({"tuio": {"input": {"listen": "0.0.0.0:1"}}})", flag).ok());
  EXPECT_EQ(flag.input.listen, "127.0.0.1:0");

  // A homography, and the transform it gives; the default is the scene bounds, y flipped.
  TuioOptions h;
  ASSERT_TRUE(
      read_tuio_section(R"({"tuio": {"input": {"homography": [2, 0, 1, 0, 3, 1, 0, 0, 1]}}})", h)
          .ok());
  throng::sim::SceneDesc scene;
  scene.bounds = {{-5, 0}, {15, 10}};
  auto t = throng::app::floor_transform(scene, h.input);
  ASSERT_TRUE(t.ok());
  double x = 0, y = 0;
  ASSERT_TRUE(t->map(0.5, 0.5, x, y));
  EXPECT_DOUBLE_EQ(x, 2.0);
  EXPECT_DOUBLE_EQ(y, 2.5);
  t = throng::app::floor_transform(scene, TuioOptions{}.input);
  ASSERT_TRUE(t.ok());
  ASSERT_TRUE(t->map(0.25, 0.0, x, y));
  EXPECT_DOUBLE_EQ(x, 0.0);
  EXPECT_DOUBLE_EQ(y, 10.0);

  const std::pair<const char*, const char*> bad[] = {
      {R"({"tuio": {"version": 3}})", "tuio/version"},
      {R"({"tuio": {"people": "dots"}})", "tuio/people"},
      {R"({"tuio": {"input": {"port": 3333}}})", "tuio/input/port: unknown key"},
      {R"({"tuio": {"input": {"listen": 3333}}})", "tuio/input/listen"},
      {R"({"tuio": {"input": {"size": [0, 1]}}})", "tuio/input/size"},
      {R"({"tuio": {"input": {"rotation": 720}}})", "tuio/input/rotation"},
      {R"({"tuio": {"input": {"homography": [1, 0, 0, 0, 1, 0, 0, 0]}}})", "tuio/input/homography"},
      {R"({"tuio": {"input": {"homography": [1, 2, 3, 2, 4, 6, 0, 0, 1]}}})", "singular"},
      {R"({"tuio": {"input": {"homography": [1, 0, 0, 0, 1, 0, 0, 0, 1], "rotation": 5}}})",
       "either a homography or"},
      {R"({"tuio": {"input": {"max_cursors": 0}}})", "tuio/input/max_cursors"},
  };
  for (const auto& [text, expected] : bad) {
    TuioOptions b;
    st = read_tuio_section(text, b);
    ASSERT_FALSE(st.ok()) << text;
    EXPECT_NE(st.message.find(expected), std::string::npos) << text << " → " << st.message;
  }
}

// A director on a shipped scene and a TUIO link sending up to `agents` objects to a liblo
// receiver on loopback.
struct LinkUnderTest {
  std::optional<throng::sim::SceneDesc> scene;
  std::unique_ptr<throng::game::Director> director;
  throng::test::OscReceiver rx;
  std::unique_ptr<throng::app::TuioLink> link;
  std::string error;  // why it did not start; empty when it did

  LinkUnderTest(const char* scene_file, uint32_t agents) {
    auto loaded = throng::scene::load_scene_file(std::string(THRONG_SOURCE_DIR) +
                                                 "/content/scenes/" + scene_file);
    if (!loaded.ok()) {
      error = loaded.error().message;
      return;
    }
    scene = *loaded;
    auto made = throng::game::Director::create(*scene, {1});
    if (!made.ok()) {
      error = made.error().message;
      return;
    }
    director = std::move(*made);
    TuioOptions o;
    o.destinations = "127.0.0.1:" + std::to_string(rx.port());
    o.agents = agents;
    auto started = throng::app::TuioLink::start(*scene, o);
    if (!started.ok()) {
      error = started.error().message;
      return;
    }
    link = std::move(*started);
  }
};

TEST(TuioLink, DirectorEventsBecomeShowControlMessages) {
  LinkUnderTest t("corridor.json", 10);
  ASSERT_EQ(t.error, "");
  auto& director = t.director;
  auto& link = t.link;
  auto& rx = t.rx;
  ASSERT_NE(link.get(), nullptr);
  // A frame tick (every second one at 60 Hz) with agents in the world.
  for (int i = 0; i < 600 && (director->world().size() == 0 || director->wire_tick() % 2 != 0);
       ++i) {
    director->tick({}, {});
  }
  ASSERT_GT(director->world().size(), 0u);
  std::vector<throng::protocol::Event> events(5);
  events[0].kind = throng::protocol::EventKind::Score;
  events[0].agent_id = 2;
  events[0].value = 5;
  events[1].kind = throng::protocol::EventKind::ModeChange;
  events[1].text = "herding";
  events[2].kind = throng::protocol::EventKind::TrackLost;
  events[2].agent_id = 77;
  events[3].kind = throng::protocol::EventKind::TrackAppeared;  // no such person: not sent
  events[3].agent_id = 78;
  events[4].kind = throng::protocol::EventKind::Notice;  // not show control
  events[4].text = "hello";
  link->after_tick(*director, events, nullptr);
  link->flush();
  std::set<std::string> paths;
  size_t bundles = 0;
  for (const auto& d : rx.drain(200ms)) {
    ASSERT_TRUE(d.decoded);
    if (d.bundle) {
      ++bundles;
      continue;
    }
    const auto& m = d.messages.at(0);
    paths.insert(m.path);
    if (m.path == "/throng/score") {
      EXPECT_EQ(m.i(0), 2);
      EXPECT_EQ(m.i(1), 5);
    } else if (m.path == "/throng/mode") {
      EXPECT_EQ(m.s(0), "herding");
    } else if (m.path == "/throng/track/leave") {
      EXPECT_EQ(m.i(0), 77);
    }
  }
  EXPECT_EQ(paths, (std::set<std::string>{"/throng/score", "/throng/mode", "/throng/track/leave"}));
  EXPECT_GE(bundles, 2u) << "a frame: the people's source and the objects'";
  EXPECT_EQ(link->counters().events, 3u);
  EXPECT_NE(link->summary().find("frames 1"), std::string::npos) << link->summary();
}

// What the tick thread pays: a snapshot on frame ticks (when the network took none) and a
// pointer handed over; the encoding is the sender thread's.
TEST(TuioLink, TheTickThreadOnlyTakesASnapshot) {
  LinkUnderTest t("plaza.json", 5000);
  ASSERT_EQ(t.error, "");
  auto& director = t.director;
  auto& link = t.link;
  auto& rx = t.rx;
  double with_snapshot_s = 0, shared_s = 0;
  int frames = 0;
  for (int tick = 0; tick < 120; ++tick) {
    director->tick({}, {});
    if (director->wire_tick() % 2 != 0) continue;
    const bool shared = (frames % 2) == 1;  // every other frame, as if the network took one
    throng::protocol::ViewPtr view = shared ? director->snapshot() : nullptr;
    const auto start = std::chrono::steady_clock::now();
    link->after_tick(*director, {}, view);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    (shared ? shared_s : with_snapshot_s) += s;
    ++frames;
    (void)rx.drain(1ms, 5ms);  // keep the socket buffer from overflowing
  }
  link->flush();
  const double half = frames / 2.0;
  std::printf(
      "%zu agents: after_tick %.1f us with its own snapshot, %.1f us with the "
      "network's; sender: %s\n",
      director->world().size(), with_snapshot_s / half * 1e6, shared_s / half * 1e6,
      link->summary().c_str());
  // A pointer handed over under a short lock: microseconds. The bound is loose because a
  // loaded machine (sanitizers, parallel tests) can preempt the thread mid-call.
  EXPECT_LT(shared_s / half, 0.02) << "a pointer handed over under a short lock";
  EXPECT_GT(link->counters().frames, 0u);
}

// The TUIO input's reader decodes on its own; the tick thread's collect() only takes the
// newest published snapshot. While a tracker floods the socket with large bundles, every
// collect() is quick and sees whole bundles: all cursors of a source from one frame (each
// frame puts all its cursors at one u), its sequence never going back.
TEST(TuioInputRuntime, CollectTakesAWholeSnapshotWhileTheReaderIsFlooded) {
  throng::sim::SceneDesc scene;
  scene.bounds = {{0, 0}, {10, 10}};
  throng::app::TuioInputOptions options;
  options.listen = "127.0.0.1:0";
  auto input = throng::app::TuioInput::start(scene, options);
  ASSERT_TRUE(input.ok()) << input.error().message;
  ASSERT_NE(*input, nullptr);
  throng::app::TuioInput& in = **input;

  constexpr int kCursors = 200;
  // fseq 0: unordered, so the tracker can send the same 500 frames round and round.
  const auto bundle = [](int32_t frame) {
    lo_bundle b = lo_bundle_new(LO_TT_IMMEDIATE);
    const auto add = [&] {
      lo_message m = lo_message_new();
      lo_bundle_add_message(b, "/tuio/2Dcur", m);
      return m;
    };
    lo_message_add(add(), "ss", "source", "flood");
    lo_message alive = add();
    lo_message_add_string(alive, "alive");
    for (int32_t i = 0; i < kCursors; ++i) lo_message_add_int32(alive, i);
    const float u = static_cast<float>(frame) / 1000.0f;
    for (int32_t i = 0; i < kCursors; ++i) {
      lo_message_add(add(), "sifffff", "set", i, u, static_cast<float>(i) / kCursors, 0.0f, 0.0f,
                     0.0f);
    }
    lo_message_add(add(), "si", "fseq", 0);
    size_t size = 0;
    void* data = lo_bundle_serialise(b, nullptr, &size);
    std::vector<uint8_t> out(static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
    std::free(data);
    lo_bundle_free_recursive(b);
    return out;
  };
  std::vector<std::vector<uint8_t>> frames;
  for (int32_t f = 1; f <= 500; ++f) frames.push_back(bundle(f));

  std::atomic<bool> stop{false};
  std::atomic<uint64_t> sent{0};
  std::thread tracker([&] {
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(in.port());
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    for (size_t k = 0; !stop && k < 200000; ++k) {  // bounded: ~0.5 s at full speed anyway
      const auto& d = frames[k % frames.size()];
      if (k > 0 && k % frames.size() == 0) std::this_thread::sleep_for(1ms);
      if (sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) >
          0) {
        sent.fetch_add(1);
      }
    }
    close(fd);
  });

  double worst_s = 0, total_s = 0;
  int collects = 0, with_cursors = 0;
  uint64_t last_sequence = 0, last_bundles = 0;
  const auto until = std::chrono::steady_clock::now() + 600ms;
  while (std::chrono::steady_clock::now() < until) {
    throng::fusion::TickTracks tracks;
    const auto start = std::chrono::steady_clock::now();
    in.collect(tracks);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    worst_s = std::max(worst_s, s);
    total_s += s;
    ++collects;
    ASSERT_LE(tracks.cameras.size(), 1u);
    if (!tracks.cameras.empty()) {
      const auto& set = tracks.cameras[0];
      EXPECT_GE(set.sequence, last_sequence);
      last_sequence = set.sequence;
      if (!set.tracks.empty()) {
        ++with_cursors;
        EXPECT_EQ(set.tracks.size(), static_cast<size_t>(kCursors));
        for (const auto& t : set.tracks) {
          EXPECT_FLOAT_EQ(t.x, set.tracks[0].x) << "cursors of two frames in one set";
        }
      }
    }
    const uint64_t bundles = in.counters().bundles;
    EXPECT_GE(bundles, last_bundles);
    last_bundles = bundles;
    std::this_thread::sleep_for(1ms);
  }
  stop = true;
  tracker.join();
  std::printf(
      "flooded TUIO input: %llu bundles sent, %llu decoded; collect() %.1f us mean, "
      "%.1f us worst over %d calls\n",
      static_cast<unsigned long long>(sent.load()),
      static_cast<unsigned long long>(in.counters().bundles), total_s / collects * 1e6,
      worst_s * 1e6, collects);
  EXPECT_GT(with_cursors, 0);
  EXPECT_GT(in.counters().bundles, 10u);
  // A copy of ~200 tracks: microseconds; loose, for a loaded machine or a sanitizer build.
  EXPECT_LT(total_s / collects, 0.002);
}

}  // namespace
