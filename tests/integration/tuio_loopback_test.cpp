// The TUIO sender on loopback, received by liblo (a lo_server on a port of its choosing):
// every datagram of a 5,000-agent frame arrives, decodes and stays within the limit; frames
// are paced; the newest frame wins when the sender is behind; show events are never
// replaced; a destination with nobody listening (ICMP port unreachable) is counted and does
// not disturb the others. Prints the figures docs/tuio.md quotes.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "support/osc_receiver.hpp"
#include "throng/tuio/sender.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using throng::protocol::AgentState;
using throng::protocol::Quantization;
using throng::protocol::View;
using throng::protocol::ViewPtr;
using throng::protocol::WireKind;
using throng::test::OscDatagram;
using throng::test::OscReceiver;
namespace tuio = throng::tuio;

Quantization scene_q() {
  Quantization q;
  q.max_x = 60.0f;
  q.max_y = 40.0f;
  q.tick_rate = 60;
  return q;
}

// A crowd of `virtual_agents` plus `people`, walking; frame k moves everyone a little.
class Crowd {
public:
  Crowd(size_t virtual_agents, size_t people) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> ux(0, 60), uy(0, 40), uv(-1.2f, 1.2f);
    for (size_t i = 0; i < virtual_agents + people; ++i) {
      agents_.push_back({ux(rng), uy(rng), uv(rng), uv(rng), i >= virtual_agents});
    }
  }
  ViewPtr frame(uint32_t tick) {
    const Quantization q = scene_q();
    auto v = std::make_shared<View>();
    v->tick = tick;
    for (size_t i = 0; i < agents_.size(); ++i) {
      Agent& a = agents_[i];
      a.x = std::clamp(a.x + a.vx / 30.0f, 0.0f, 60.0f);
      a.y = std::clamp(a.y + a.vy / 30.0f, 0.0f, 40.0f);
      v->agents.push_back(q.quantize(static_cast<uint32_t>(i + 1), a.x, a.y, a.vx, a.vy,
                                     std::numeric_limits<float>::quiet_NaN(),
                                     a.person ? WireKind::Tracked : WireKind::Virtual, 0, 0));
    }
    return v;
  }

private:
  struct Agent {
    float x, y, vx, vy;
    bool person;
  };
  std::vector<Agent> agents_;
};

tuio::SenderConfig sender_config(size_t max_agents) {
  tuio::SenderConfig c;
  c.encoder.host = "127.0.0.1";
  c.encoder.objects.max_agents = max_agents;
  return c;
}

std::vector<tuio::Destination> to(const std::vector<int>& ports) {
  std::vector<tuio::Endpoint> endpoints;
  for (const int p : ports) endpoints.push_back({"127.0.0.1", static_cast<uint16_t>(p)});
  auto d = tuio::open_destinations(endpoints);
  EXPECT_TRUE(d.ok()) << d.error().message;
  return std::move(*d);
}

// A UDP port with nobody listening: bound, read, closed.
int dead_port() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

struct FrameView {  // what one frame's bundles say, by source
  std::map<std::string, std::set<int32_t>> alive;
  std::set<int32_t> fseqs;
  size_t datagrams = 0, largest = 0, cursors = 0, objects = 0;
};

FrameView check(const std::vector<OscDatagram>& datagrams, size_t limit) {
  FrameView f;
  for (const OscDatagram& d : datagrams) {
    EXPECT_TRUE(d.decoded);
    EXPECT_LE(d.bytes, limit);
    if (!d.bundle) continue;
    ++f.datagrams;
    f.largest = std::max(f.largest, d.bytes);
    EXPECT_GE(d.messages.size(), 3u);
    if (d.messages.size() < 3) continue;
    const std::string source = d.messages[0].s(1);
    std::set<int32_t> ids;
    for (size_t k = 1; k < d.messages[1].args.size(); ++k) ids.insert(d.messages[1].i(k));
    for (size_t k = 2; k + 1 < d.messages.size(); ++k) {
      EXPECT_TRUE(ids.contains(d.messages[k].i(1)));
    }
    for (const auto& m : d.messages) {
      for (size_t t = 1; t < m.types.size(); ++t) {
        EXPECT_TRUE(m.s(0) == "source" || m.types[t] == 'i' || m.types[t] == 'f');
      }
    }
    (d.messages[0].path == "/tuio/2Dcur" ? f.cursors : f.objects) += ids.size();
    f.alive[source] = ids;
    f.fseqs.insert(d.messages.back().i(1));
  }
  return f;
}

// A receive buffer smaller than this (net.core.rmem_max on a default CI host: 208 KiB) can
// lose datagrams of a 430 kB frame when the host is busy however it is paced: then each frame
// need not be complete, but every source must arrive whole in some frame and what arrives must
// agree.
constexpr size_t kWholeFrameBuffer = 1 << 20;

// Every source seen in any frame, with its alive ids.
using Sources = std::map<std::string, std::set<int32_t>>;
size_t ids_in(const Sources& sources) {
  std::set<int32_t> all;
  for (const auto& [name, ids] : sources) all.insert(ids.begin(), ids.end());
  return all.size();
}

TEST(TuioLoopback, FiveThousandAgentsArriveWithinTheLimitPaced) {
  OscReceiver rx;
  tuio::SenderConfig config = sender_config(5000);
  config.pacing.window_s = 0.050;  // room for a busy receiver thread
  auto sender = tuio::Sender::start(scene_q(), config, to({rx.port()}));
  ASSERT_TRUE(sender.ok()) << sender.error().message;
  const bool whole = rx.receive_buffer() >= kWholeFrameBuffer;
  if (!whole) {
    std::printf("receive buffer %zu bytes (net.core.rmem_max): frames may arrive in part\n",
                rx.receive_buffer());
  }
  Crowd crowd(5000, 30);
  Sources seen;
  int32_t last_fseq = 0;
  double busy_ms_sum = 0, wall_ms_sum = 0;
  const int frames = 6;
  for (int k = 0; k < frames; ++k) {
    const auto start = Clock::now();
    (*sender)->submit(crowd.frame(static_cast<uint32_t>(k * 2)), k / 30.0);
    ASSERT_TRUE((*sender)->wait_idle(10.0));
    wall_ms_sum += std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    busy_ms_sum += (*sender)->counters().last_frame_seconds * 1000.0;
    const FrameView f = check(rx.drain(100ms), tuio::kLoopbackDatagramBytes);
    for (const auto& [name, ids] : f.alive) seen[name] = ids;
    if (whole) {
      ASSERT_EQ(f.fseqs.size(), 1u) << "one fseq per frame";
      EXPECT_EQ(f.objects, 5000u);
      EXPECT_EQ(f.cursors, 30u);
    } else {
      ASSERT_LE(f.fseqs.size(), 1u) << "one fseq per frame";
      if (f.fseqs.empty()) continue;
    }
    EXPECT_GT(*f.fseqs.begin(), last_fseq);
    last_fseq = *f.fseqs.begin();
    if (k == frames - 1) {
      std::printf(
          "5,000 agents + 30 people, loopback: %zu datagrams (sources) per frame, "
          "largest %zu bytes; encode + send %.2f ms per frame (sender thread), "
          "paced over %.1f ms\n",
          f.datagrams, f.largest, busy_ms_sum / frames, wall_ms_sum / frames);
    }
  }
  const tuio::SenderCounters c = (*sender)->counters();
  EXPECT_EQ(c.frames, static_cast<uint64_t>(frames));
  EXPECT_EQ(c.refused + c.dropped + c.failed, 0u);
  EXPECT_LE(c.largest_datagram, tuio::kLoopbackDatagramBytes);
  EXPECT_EQ(seen.size(), c.sources) << "every source arrived whole at least once";
  EXPECT_EQ(ids_in(seen), 5030u);
}

// A transport that records when each datagram went and can be slow.
class RecordingTransport final : public tuio::Transport {
public:
  struct Log {
    std::mutex mutex;
    std::vector<Clock::time_point> times;
    std::vector<std::vector<uint8_t>> datagrams;
  };
  RecordingTransport(std::shared_ptr<Log> log, std::chrono::microseconds delay)
      : log_(std::move(log)), delay_(delay) {}
  Outcome send(std::span<const uint8_t> d) override {
    if (delay_.count() > 0) std::this_thread::sleep_for(delay_);
    std::lock_guard lock(log_->mutex);
    log_->times.push_back(Clock::now());
    log_->datagrams.emplace_back(d.begin(), d.end());
    return Outcome::Sent;
  }

private:
  std::shared_ptr<Log> log_;
  std::chrono::microseconds delay_;
};

TEST(TuioLoopback, DatagramsOfALargeFrameAreSpreadOverThePacingWindow) {
  auto log = std::make_shared<RecordingTransport::Log>();
  std::vector<tuio::Destination> d(1);
  d[0].name = "recorder";
  d[0].transport = std::make_unique<RecordingTransport>(log, 0us);
  tuio::SenderConfig c = sender_config(5000);
  c.pacing.window_s = 0.030;
  c.pacing.burst_bytes = 16 * 1024;
  auto sender = tuio::Sender::start(scene_q(), c, std::move(d));
  ASSERT_TRUE(sender.ok());
  Crowd crowd(5000, 0);
  (*sender)->submit(crowd.frame(0), 0.0);
  ASSERT_TRUE((*sender)->wait_idle(10.0));
  std::lock_guard lock(log->mutex);
  ASSERT_GT(log->times.size(), 50u);
  const double spread_ms =
      std::chrono::duration<double, std::milli>(log->times.back() - log->times.front()).count();
  EXPECT_GE(spread_ms, 25.0) << "about the 30 ms window";
  EXPECT_LT(spread_ms, 500.0);
  // No burst (datagrams closer than the pause) carries more than burst_bytes.
  size_t burst = 0, worst = 0;
  for (size_t i = 0; i < log->times.size(); ++i) {
    if (i > 0 && log->times[i] - log->times[i - 1] > 200us) burst = 0;
    burst += log->datagrams[i].size();
    worst = std::max(worst, burst);
  }
  EXPECT_LE(worst, c.pacing.burst_bytes);
}

TEST(TuioLoopback, TheNewestFrameWinsWhenTheSenderIsBehind) {
  auto log = std::make_shared<RecordingTransport::Log>();
  std::vector<tuio::Destination> d(1);
  d[0].name = "slow";
  d[0].transport = std::make_unique<RecordingTransport>(log, 2ms);  // ~8 ms a frame
  auto sender = tuio::Sender::start(scene_q(), sender_config(150), std::move(d));
  ASSERT_TRUE(sender.ok());
  Crowd crowd(150, 2);
  const int submitted = 60;
  for (int k = 0; k < submitted; ++k) {
    (*sender)->submit(crowd.frame(static_cast<uint32_t>(k)), k / 60.0);
    std::this_thread::sleep_for(1ms);  // a 1 kHz tick thread: faster than the sender
  }
  (*sender)->submit({tuio::ShowEvent::mode("herding")});
  ASSERT_TRUE((*sender)->wait_idle(10.0));
  const tuio::SenderCounters c = (*sender)->counters();
  EXPECT_GT(c.frames_skipped, 0u);
  EXPECT_EQ(c.frames + c.frames_skipped, static_cast<uint64_t>(submitted));
  EXPECT_EQ(c.events, 1u) << "events are never replaced";
  // The last frame sent is the last one submitted: fseq of the final datagrams is the largest.
  throng::test::OscDecoder decoder;
  std::lock_guard lock(log->mutex);
  int32_t previous = 0;
  bool mode_seen = false;
  for (const auto& bytes : log->datagrams) {
    const OscDatagram dg = decoder.decode(bytes);
    ASSERT_TRUE(dg.decoded);
    if (!dg.bundle) {
      mode_seen = mode_seen || dg.messages.at(0).path == "/throng/mode";
      continue;
    }
    const int32_t fseq = dg.messages.back().i(1);
    EXPECT_GE(fseq, previous);
    previous = fseq;
  }
  EXPECT_TRUE(mode_seen);
  EXPECT_EQ(previous, static_cast<int32_t>(c.frames));
}

TEST(TuioLoopback, AReceiverThatIsDownIsCountedAndTheOthersGetEverything) {
  OscReceiver rx;
  const int down = dead_port();
  tuio::SenderConfig config = sender_config(500);
  config.pacing.window_s = 0.050;
  auto sender = tuio::Sender::start(scene_q(), config, to({down, rx.port()}));
  ASSERT_TRUE(sender.ok()) << sender.error().message;
  const bool whole = rx.receive_buffer() >= kWholeFrameBuffer;
  Sources seen;
  Crowd crowd(500, 5);
  size_t received_datagrams = 0;
  std::vector<tuio::ShowEvent> events = {tuio::ShowEvent::enter(501, 10, 10),
                                         tuio::ShowEvent::score(1, 3), tuio::ShowEvent::leave(501)};
  (*sender)->submit(events);
  std::set<std::string> paths;
  for (int k = 0; k < 20; ++k) {
    (*sender)->submit(crowd.frame(static_cast<uint32_t>(k)), k / 30.0);
    ASSERT_TRUE((*sender)->wait_idle(10.0));
    const auto got = rx.drain(50ms);
    for (const auto& d : got) {
      if (!d.bundle) paths.insert(d.messages.at(0).path);
    }
    const FrameView f = check(got, tuio::kLoopbackDatagramBytes);
    EXPECT_LE(f.fseqs.size(), 1u);
    for (const auto& [name, ids] : f.alive) seen[name] = ids;
    if (whole) {
      EXPECT_EQ(f.objects, 500u) << "frame " << k;
      EXPECT_EQ(f.cursors, 5u);
    }
    received_datagrams += f.datagrams;
  }
  EXPECT_EQ(ids_in(seen), 505u) << "every source arrived whole at least once";
  EXPECT_EQ(paths,
            (std::set<std::string>{"/throng/track/enter", "/throng/track/leave", "/throng/score"}));
  const tuio::SenderCounters c = (*sender)->counters();
  EXPECT_EQ(c.frames, 20u);
  EXPECT_GT(c.refused, 0u) << "ICMP port unreachable comes back as ECONNREFUSED";
  EXPECT_EQ(c.failed, 0u);
  EXPECT_GT(received_datagrams, 20u * 2);
  std::printf(
      "down receiver: %llu datagrams refused of %llu handed over, %zu received by the "
      "live one\n",
      static_cast<unsigned long long>(c.refused),
      static_cast<unsigned long long>(c.datagrams + c.refused), received_datagrams);
}

// A receiver that starts after the sender (or lost a datagram) still sees agents that stand
// still: a reference TUIO client creates one only on its set, so alive alone would leave them
// invisible for ever.
TEST(TuioLoopback, AReceiverThatStartsLateGetsEveryStandingAgentWithinASecond) {
  const int port = dead_port();
  auto sender = tuio::Sender::start(scene_q(), sender_config(300), to({port}));
  ASSERT_TRUE(sender.ok()) << sender.error().message;
  Crowd crowd(300, 4);
  const ViewPtr still = crowd.frame(0);  // the same frame every tick: nobody moves
  const Quantization q = scene_q();
  const auto start = Clock::now();
  const auto now_s = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  int tick = 0;
  const auto step = [&] {
    (*sender)->submit(still, now_s());
    EXPECT_TRUE((*sender)->wait_idle(10.0));
    ++tick;
    std::this_thread::sleep_for(16ms);
  };
  while (tick < 10) step();  // every agent's set went out before anyone listened
  OscReceiver rx(port);
  ASSERT_EQ(rx.port(), port);
  const double joined_s = now_s();
  std::map<int32_t, std::pair<float, float>> got;  // session id → x y from its set
  while (got.size() < still->agents.size() && now_s() - joined_s < 1.5) {
    step();
    for (const OscDatagram& d : rx.drain(1ms, 50ms)) {
      if (!d.bundle) continue;
      for (size_t k = 2; k + 1 < d.messages.size(); ++k) {
        const auto& m = d.messages[k];
        const size_t x = m.path == "/tuio/2Dcur" ? 2 : 3;  // 2Dobj: class id before x
        got[m.i(1)] = {m.f(x), m.f(x + 1)};
      }
    }
  }
  const double took_s = now_s() - joined_s;
  EXPECT_LE(took_s, 1.3) << "within about the 1 s resend";
  ASSERT_EQ(got.size(), still->agents.size());
  for (const AgentState& a : still->agents) {
    const auto it = got.find(tuio::session_id(a.id));
    ASSERT_NE(it, got.end()) << a.id;
    EXPECT_NEAR(it->second.first, q.x_of(a) / 60.0f, 1e-4f);
    EXPECT_NEAR(it->second.second, 1.0f - q.y_of(a) / 40.0f, 1e-4f);
  }
  std::printf("late receiver: all %zu agents after %.2f s\n", got.size(), took_s);
}

// Whether this machine can route to `ip` at all (a container with only loopback cannot).
bool routable(const char* ip) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(3333);
  inet_pton(AF_INET, ip, &to.sin_addr);
  const bool ok = connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0;
  close(fd);
  return ok;
}

TEST(TuioLoopback, DatagramLimitsFollowTheDestination) {
  auto forced = tuio::open_destinations({{"127.0.0.1", 3333}}, 1200);
  ASSERT_TRUE(forced.ok());
  EXPECT_EQ((*forced)[0].max_datagram_bytes, 1200u);
  EXPECT_FALSE(tuio::open_destinations({{"no-such-host.invalid", 3333}}).ok());
  auto local = tuio::open_destinations({{"127.0.0.1", 3333}});
  ASSERT_TRUE(local.ok()) << local.error().message;
  EXPECT_EQ((*local)[0].max_datagram_bytes, tuio::kLoopbackDatagramBytes);
  EXPECT_EQ((*local)[0].local_address, "127.0.0.1");
  if (!routable("192.0.2.1")) GTEST_SKIP() << "no route off this host: off-host limits untested";
  auto d = tuio::open_destinations({{"127.0.0.1", 3333}, {"192.0.2.1", 3333}});
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ((*d)[0].max_datagram_bytes, tuio::kLoopbackDatagramBytes);
  EXPECT_EQ((*d)[1].max_datagram_bytes, tuio::kNetworkDatagramBytes);
  // A broadcast address is allowed (SO_BROADCAST) and is not loopback.
  auto broadcast = tuio::open_destinations({{"255.255.255.255", 3333}});
  ASSERT_TRUE(broadcast.ok()) << broadcast.error().message;
  EXPECT_EQ((*broadcast)[0].max_datagram_bytes, tuio::kNetworkDatagramBytes);
}

}  // namespace
