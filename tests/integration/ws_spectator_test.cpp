// WebSocket spectators (SPEC.md §11): the real path, ops::HttpServer's upgrade route handing
// connections to a net::Server, with a Beast client on loopback decoding what it gets. Every
// wait is bounded; servers listen on 127.0.0.1, ephemeral ports.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "integration/net_server_raw_client.hpp"
#include "integration/ws_test_client.hpp"
#include "throng/net/server.hpp"
#include "throng/net/websocket.hpp"
#include "throng/ops/http_server.hpp"

namespace throng::test {
namespace {

using protocol::Drop;
using protocol::Role;

class WsSpectatorTest : public ::testing::Test {
protected:
  void start(net::ServerConfig config = {}, size_t agents = 200) {
    config.bind_address = "127.0.0.1";
    config.port = 0;
    auto s = net::Server::start(config, test_scene(), quant_);
    ASSERT_TRUE(s.ok()) << s.error().message;
    server_ = std::move(*s);
    ops::HttpServerConfig hc;
    hc.bind_address = "127.0.0.1";
    hc.port = 0;
    http_ = std::make_unique<ops::HttpServer>(hc);
    ASSERT_TRUE(
        http_
            ->upgrade_route(
                "/ws",
                [this](boost::asio::ip::tcp::socket socket,
                       boost::beast::http::request<boost::beast::http::empty_body> request) {
                  server_->adopt_websocket({std::move(socket), std::move(request)});
                })
            .ok());
    ASSERT_TRUE(http_->start().ok());
    publisher_ = std::make_unique<Publisher>(*server_, quant_, agents);
  }
  void TearDown() override {
    publisher_.reset();
    http_.reset();  // before the server its handler posts to
    server_.reset();
  }
  [[nodiscard]] uint16_t ws_port() const { return http_->port(); }
  [[nodiscard]] net::Counters counters() const { return server_->counters(); }
  std::unique_ptr<WsSpectator> spectator(int rcvbuf = 0) {
    auto c = std::make_unique<WsSpectator>(ws_port(), quant_, rcvbuf);
    EXPECT_TRUE(c->ws.ok()) << "the WebSocket upgrade failed";
    return c;
  }
  template <class Pred>
  bool eventually(Pred pred, std::chrono::milliseconds timeout = 3000ms) {
    const auto until = Clock::now() + timeout;
    while (!pred() && Clock::now() < until) std::this_thread::sleep_for(5ms);
    return pred();
  }

  protocol::Quantization quant_ = test_quantization();
  std::unique_ptr<net::Server> server_;
  std::unique_ptr<ops::HttpServer> http_;
  std::unique_ptr<Publisher> publisher_;
};

TEST_F(WsSpectatorTest, StreamsSnapshotsThatDecodeToThePublishedWorld) {
  start();
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  EXPECT_EQ(c->welcome->role, Role::Spectator);
  EXPECT_FALSE(c->welcome->encrypted);
  EXPECT_EQ(c->welcome->scene.name, test_scene().name);
  EXPECT_TRUE(eventually([&] { return counters().ws_clients == 1; }));
  EXPECT_EQ(counters().clients_by_role[static_cast<size_t>(Role::Spectator)], 1u);

  // Every snapshot decodes against a baseline this client holds, and is the world as
  // published at its tick.
  uint64_t matched = 0, wrong = 0;
  const auto until = Clock::now() + 10s;
  while (matched < 90 && Clock::now() < until && !c->ws.closed()) {
    if (!c->pump(50ms)) continue;
    const auto truth = publisher_->view_at(c->latest->tick);
    ASSERT_NE(truth, nullptr) << "a snapshot of a tick never published: " << c->latest->tick;
    const std::string diff = compare_views(*c->latest, *truth, 0.5f);
    if (!diff.empty() && wrong++ == 0) ADD_FAILURE() << "tick " << c->latest->tick << ": " << diff;
    ++matched;
  }
  EXPECT_EQ(matched, 90u) << "too few snapshots in 10 s";
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(c->decode_failures, 0u);
  EXPECT_EQ(c->bad_messages, 0u);
  // Written means acknowledged: after the first full snapshot the server codes deltas.
  EXPECT_GE(c->deltas, matched - 3) << c->full_snapshots << " full snapshots";
  EXPECT_EQ(counters().drops, (net::Counters{}).drops) << "the spectator caused drops";

  // A Bye ends the session at once.
  ASSERT_TRUE(c->ws.send_control(protocol::Bye{protocol::ByeReason::Normal, "done"}));
  EXPECT_TRUE(eventually([&] { return counters().clients == 0 && counters().ws_clients == 0; }));
  EXPECT_TRUE(c->ws.wait_closed(3000ms));
}

TEST_F(WsSpectatorTest, GetsStatsAndTheStandingEvents) {
  start();
  protocol::Event mode;
  mode.kind = protocol::EventKind::ModeChange;
  mode.value = 2;
  mode.text = "herding";
  server_->publish_event(mode);
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  const auto until = Clock::now() + 4s;
  while ((c->stats == 0 || c->events.empty()) && Clock::now() < until) c->pump(50ms);
  ASSERT_FALSE(c->events.empty()) << "a late joiner was not told the mode";
  EXPECT_EQ(c->events.front().kind, protocol::EventKind::ModeChange);
  EXPECT_EQ(c->events.front().text, "herding");
  EXPECT_GT(c->stats, 0u) << "no ServerStats within 4 s";

  protocol::Event notice;
  notice.kind = protocol::EventKind::Notice;
  notice.text = "hello browsers";
  server_->publish_event(notice);
  const auto until2 = Clock::now() + 3s;
  while (c->events.back().text != notice.text && Clock::now() < until2) c->pump(50ms);
  EXPECT_EQ(c->events.back().text, notice.text);
}

// The bucket that limits a UDP client limits a WebSocket: over a few seconds the bytes on the
// wire stay within budget × time + the bucket's depth (0.5 s) + one snapshot of debt.
TEST_F(WsSpectatorTest, BandwidthBudgetHolds) {
  net::ServerConfig config;
  // The crowd's shared deltas cost about 70 kbit/s (1,000 agents on circles, 30 Hz): this
  // budget affords a third of that, so the server must skip and thin.
  config.budget_bps = 24'000;
  start(config, 1000);
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  ASSERT_TRUE(c->receive(3, 5000ms));
  // Drain what was queued before measuring (the first full snapshot borrowed ahead).
  const auto settle = Clock::now() + 1500ms;
  while (Clock::now() < settle) c->pump(20ms);
  const uint64_t bytes0 = c->ws.bytes_received();
  const uint64_t snaps0 = c->snapshots;
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < 4s) c->pump(20ms);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  // Received message bytes, plus the 2-4 bytes of WebSocket header per message the server
  // counts too (bounded here by the header it charges per part).
  const double bits = static_cast<double>(c->ws.bytes_received() - bytes0) * 8.0;
  const double allowed =
      config.budget_bps * (seconds + 0.5) + 8.0 * static_cast<double>(c->largest_snapshot_bytes);
  EXPECT_LE(bits, allowed) << bits / seconds << " bit/s over " << seconds << " s";
  std::printf(
      "budget %u bit/s: received %.0f bit/s over %.1f s, %llu snapshots (own views %llu, "
      "budget skips %llu)\n",
      config.budget_bps, bits / seconds, seconds,
      static_cast<unsigned long long>(c->snapshots - snaps0),
      static_cast<unsigned long long>(counters().per_client_views),
      static_cast<unsigned long long>(counters().budget_skips));
  // And the budget is what limits it: the client still gets a useful stream.
  EXPECT_GE(bits / seconds, 0.5 * config.budget_bps);
  EXPECT_GE(c->snapshots - snaps0, 10u);
  EXPECT_EQ(c->decode_failures, 0u);
  EXPECT_GT(counters().budget_skips + counters().per_client_views, 0u)
      << "the budget never came into play";
}

// WebSocket and UDP spectators in step sit on the same baselines, so a frame costs one
// encode however many watch, by either transport.
TEST_F(WsSpectatorTest, WebSocketAndUdpSpectatorsShareEncodes) {
  start();
  std::vector<std::unique_ptr<StreamingClient>> udp;
  for (int i = 0; i < 4; ++i) {
    udp.push_back(std::make_unique<StreamingClient>(server_->port(), quant_));
    ASSERT_TRUE(udp.back()->ok());
  }
  constexpr int kWs = 8;
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> ws_snapshots{0}, ws_failures{0};
  std::vector<std::thread> readers;
  std::atomic<int> welcomed{0};
  for (int i = 0; i < kWs; ++i) {
    readers.emplace_back([&] {
      WsSpectator c(ws_port(), quant_);
      if (!c.hello()) return;
      ++welcomed;
      uint64_t seen = 0;
      while (!stop && !c.ws.closed()) {
        c.pump(20ms);
        ws_snapshots += c.snapshots - seen;
        seen = c.snapshots;
      }
      ws_failures += c.decode_failures;
    });
  }
  EXPECT_TRUE(eventually([&] { return welcomed == kWs; }, 5000ms));
  std::this_thread::sleep_for(1s);  // everyone past the first full snapshot
  const net::Counters a = counters();
  const uint64_t ws_a = ws_snapshots;
  std::this_thread::sleep_for(2s);
  const net::Counters b = counters();
  const uint64_t ws_b = ws_snapshots;
  stop = true;
  for (auto& t : readers) t.join();
  const double frames = static_cast<double>(b.snapshot_ticks - a.snapshot_ticks);
  const double encodes = static_cast<double>(b.encodes - a.encodes);
  std::printf(
      "%d ws + %zu udp spectators: %.0f frames, %.2f encodes per frame, %.0f cache hits, "
      "%.3f ms network thread per frame\n",
      kWs, udp.size(), frames, encodes / frames,
      static_cast<double>(b.encode_cache_hits - a.encode_cache_hits),
      (b.snapshot_tick_ms - a.snapshot_tick_ms) / frames);
  ASSERT_GT(frames, 30.0);
  EXPECT_LE(encodes / frames, 1.5) << "clients on different baselines";
  EXPECT_GE(static_cast<double>(ws_b - ws_a), 0.8 * kWs * frames) << "the WebSockets fell behind";
  EXPECT_EQ(ws_failures.load(), 0u);
  for (auto& u : udp) EXPECT_TRUE(u->receives(3));
}

TEST_F(WsSpectatorTest, MaxClientsCountsWebSocketAndUdpTogether) {
  net::ServerConfig config;
  config.max_clients = 2;
  start(config);
  StreamingClient udp(server_->port(), quant_);
  ASSERT_TRUE(udp.ok());
  auto first = spectator();
  ASSERT_TRUE(first->hello());
  auto second = spectator();
  EXPECT_FALSE(second->hello());
  ASSERT_TRUE(second->reject.has_value());
  EXPECT_EQ(second->reject->code, protocol::RejectCode::ServerFull);
  RawClient tcp(server_->port(), quant_);
  const auto r = tcp.hello(Role::Spectator);
  ASSERT_TRUE(r.reject.has_value());
  EXPECT_EQ(r.reject->code, protocol::RejectCode::ServerFull);
  EXPECT_EQ(counters().clients, 2u);
  EXPECT_EQ(counters().clients_by_role[static_cast<size_t>(Role::Spectator)], 2u);
  EXPECT_EQ(counters().ws_clients, 1u);
  EXPECT_TRUE(udp.receives(3));
  EXPECT_TRUE(first->receive(3));
}

TEST_F(WsSpectatorTest, OnlySpectatorsOfThisVersion) {
  start();
  for (const Role role : {Role::Player, Role::Operator, Role::Vision}) {
    auto c = spectator();
    EXPECT_FALSE(c->hello(role));
    ASSERT_TRUE(c->reject.has_value());
    EXPECT_EQ(c->reject->code, protocol::RejectCode::BadRequest);
    EXPECT_EQ(c->reject->reason, "the WebSocket carries spectators only");
    EXPECT_TRUE(c->ws.wait_closed(3000ms));
  }
  auto old = spectator();
  EXPECT_FALSE(old->hello(Role::Spectator, protocol::kProtocolVersion + 1));
  ASSERT_TRUE(old->reject.has_value());
  EXPECT_EQ(old->reject->code, protocol::RejectCode::VersionMismatch);
  EXPECT_TRUE(old->ws.wait_closed(3000ms));
  EXPECT_EQ(counters().clients, 0u);
  EXPECT_EQ(drops(counters(), Drop::BadVersion), 1u);
}

TEST_F(WsSpectatorTest, BadMessagesAreDroppedAndCountedAndOthersKeepStreaming) {
  start();
  auto good = spectator();
  ASSERT_TRUE(good->hello());
  auto bad = spectator();
  ASSERT_TRUE(bad->hello());
  ASSERT_TRUE(bad->receive(2));

  std::vector<uint8_t> bye = {0x01};
  const auto frame = protocol::encode_frame(protocol::Bye{protocol::ByeReason::Normal, "x"});
  bye.insert(bye.end(), frame.begin(), frame.end());
  std::vector<uint8_t> trailing = bye;
  trailing.push_back(0);
  std::vector<uint8_t> cut(bye.begin(), bye.end() - 1);
  std::vector<uint8_t> unknown_type = {0x01, 1, 0, 0, 0, 200};
  std::vector<uint8_t> datagram = {0x02, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13};
  const std::vector<std::vector<uint8_t>> garbage = {{},  {0x07, 1, 2, 3}, datagram, trailing,
                                                     cut, unknown_type,    {0x01}};
  const uint64_t before = counters().ws_bad_messages;
  EXPECT_TRUE(bad->ws.send_message(std::vector<uint8_t>{'h', 'i'}, true));  // text
  for (const auto& m : garbage) EXPECT_TRUE(bad->ws.send_message(m));
  const uint64_t sent = 1 + garbage.size();
  EXPECT_TRUE(eventually([&] { return counters().ws_bad_messages >= before + sent; }));
  EXPECT_EQ(counters().ws_bad_messages, before + sent);
  EXPECT_EQ(drops(counters(), Drop::BadType), 1u);  // the unknown control type
  // Dropped, not fatal: the misbehaving one streams on, and so does everyone else.
  EXPECT_TRUE(bad->receive(5));
  EXPECT_TRUE(good->receive(5));
  EXPECT_EQ(counters().ws_clients, 2u);

  // Over 64 KiB ends its connection; the others are untouched.
  const std::vector<uint8_t> huge(70 * 1024, 0x01);
  bad->ws.send_message(huge);
  EXPECT_TRUE(bad->ws.wait_closed(3000ms));
  EXPECT_TRUE(eventually([&] { return counters().ws_clients == 1; }));
  EXPECT_EQ(counters().ws_bad_messages, before + sent + 1);
  EXPECT_TRUE(good->receive(5));
  EXPECT_EQ(good->decode_failures, 0u);
}

TEST_F(WsSpectatorTest, SlowReaderIsDisconnectedAndCounted) {
  net::ServerConfig config;
  config.tcp_queue_bytes = 64 * 1024;
  start(config);
  auto good = spectator();
  ASSERT_TRUE(good->hello());
  auto slow = spectator(4096);
  ASSERT_TRUE(slow->hello());
  // The slow one never reads again; the good one keeps reading throughout. Events (about
  // 4 MB/s) fill the slow one's socket buffers, then its queue.
  protocol::Event e;
  e.kind = protocol::EventKind::Notice;
  e.text = std::string(1000, 'x');
  const auto until = Clock::now() + 20s;
  while (counters().slow_disconnects == 0 && Clock::now() < until) {
    for (int i = 0; i < 20; ++i) server_->publish_event(e);
    const auto next = Clock::now() + 5ms;
    while (Clock::now() < next) good->pump(1ms);
  }
  EXPECT_EQ(counters().slow_disconnects, 1u) << "the slow reader was never dropped";
  EXPECT_TRUE(eventually([&] { return counters().ws_clients == 1; }));
  EXPECT_TRUE(good->receive(5));
  EXPECT_EQ(good->decode_failures, 0u);
}

TEST_F(WsSpectatorTest, NoHelloInTimeIsClosed) {
  net::ServerConfig config;
  config.ws_hello_timeout_s = 0.3;  // a WebSocket's own, shorter than TCP's (10 s here)
  start(config);
  auto c = spectator();
  const auto t0 = Clock::now();
  while (!c->ws.closed() && Clock::now() - t0 < 5s) c->pump(50ms);
  EXPECT_TRUE(c->ws.closed());
  ASSERT_TRUE(c->bye.has_value()) << "closed without saying why";
  EXPECT_EQ(c->bye->reason, protocol::ByeReason::Timeout);
  EXPECT_LT(Clock::now() - t0, 3s);
  EXPECT_EQ(counters().clients, 0u);
}

uint64_t refusals(const net::Counters& c, net::WsRefusal why) {
  return c.ws_refusals[static_cast<size_t>(why)];
}

// A page that opens WebSockets and never says Hello takes only the WebSockets' own small
// allowance: players, operators and vision still get in over TCP.
TEST_F(WsSpectatorTest, SilentWebSocketsDoNotLockOutTcp) {
  net::ServerConfig config;
  config.max_clients = 2;
  config.ws_hello_timeout_s = 60;  // they stay for the whole test
  start(config);
  constexpr int kOpened = 80;  // beyond max_clients plus TCP's 64 spare
  std::vector<std::unique_ptr<WsClient>> silent;
  int upgraded = 0;
  for (int i = 0; i < kOpened; ++i) {
    silent.push_back(std::make_unique<WsClient>(ws_port()));
    if (silent.back()->ok()) ++upgraded;
  }
  EXPECT_LT(upgraded, kOpened) << "no allowance for WebSockets without a Hello";
  EXPECT_GT(upgraded, 0);
  EXPECT_TRUE(eventually([&] {
    return refusals(counters(), net::WsRefusal::Pending) ==
           static_cast<uint64_t>(kOpened - upgraded);
  }));
  RawClient tcp(server_->port(), quant_);
  const auto r = tcp.hello(Role::Spectator);
  EXPECT_TRUE(r.welcome.has_value()) << "a TCP client was locked out by silent WebSockets";
  // Closing them makes room again.
  silent.clear();
  EXPECT_TRUE(eventually([&] {
    WsSpectator c(ws_port(), quant_);
    return c.ws.ok() && c.hello();
  }));
}

TEST_F(WsSpectatorTest, WebSocketSessionsHaveTheirOwnCap) {
  net::ServerConfig config;
  config.max_clients = 3;
  config.max_ws_clients = 1;
  start(config);
  auto first = spectator();
  ASSERT_TRUE(first->hello());
  auto second = spectator();
  EXPECT_FALSE(second->hello());
  ASSERT_TRUE(second->reject.has_value());
  EXPECT_EQ(second->reject->code, protocol::RejectCode::ServerFull);
  EXPECT_EQ(refusals(counters(), net::WsRefusal::Full), 1u);
  RawClient tcp(server_->port(), quant_);
  EXPECT_TRUE(tcp.hello(Role::Spectator).welcome.has_value()) << "TCP has room left";
  EXPECT_EQ(counters().ws_clients, 1u);
  EXPECT_TRUE(first->receive(3));
}

// Cross-site WebSocket hijacking (SPEC.md §11.1): a page of another origin gets 403.
TEST_F(WsSpectatorTest, PagesOfOtherOriginsAreRefused) {
  net::ServerConfig config;
  config.ws_allowed_origins = {"http://kiosk.example:8080"};
  start(config);
  const std::string own = "http://127.0.0.1:" + std::to_string(ws_port());
  for (const char* origin :
       {"http://evil.example", "null", "http://127.0.0.1:1", "http://kiosk.example"}) {
    WsClient c(ws_port(), 0, "/ws", origin);
    EXPECT_FALSE(c.ok()) << origin;
    EXPECT_EQ(c.status(), 403u) << origin;
  }
  EXPECT_TRUE(eventually([&] { return refusals(counters(), net::WsRefusal::Origin) == 4; }));
  for (const std::string& origin : {std::string(), own, std::string("HTTP://KIOSK.example:8080")}) {
    WsSpectator c(ws_port(), quant_, 0, origin);
    ASSERT_TRUE(c.ws.ok()) << "'" << origin << "' refused";
    EXPECT_TRUE(c.hello()) << origin;
    EXPECT_TRUE(c.receive(2)) << origin;
  }
  EXPECT_EQ(refusals(counters(), net::WsRefusal::Origin), 4u);
}

TEST_F(WsSpectatorTest, AnyOriginWithAStar) {
  net::ServerConfig config;
  config.ws_allowed_origins = {"*"};
  start(config);
  WsSpectator c(ws_port(), quant_, 0, "http://elsewhere.example");
  ASSERT_TRUE(c.ws.ok());
  EXPECT_TRUE(c.hello());
}

// A client that keeps sending bad messages is closed, counted; a few are only dropped.
TEST_F(WsSpectatorTest, ManyBadMessagesCloseTheConnection) {
  start();
  auto good = spectator();
  ASSERT_TRUE(good->hello());
  auto bad = spectator();
  ASSERT_TRUE(bad->hello());
  const std::vector<uint8_t> junk = {0x07, 1, 2, 3};
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(bad->ws.send_message(junk));
  EXPECT_TRUE(eventually([&] { return counters().ws_bad_messages >= 10; }));
  EXPECT_TRUE(bad->receive(2)) << "closed after a few bad messages";
  for (int i = 0; i < 40 && !bad->ws.closed(); ++i) bad->ws.send_message(junk);
  const auto until = Clock::now() + 4s;
  while (!bad->ws.closed() && Clock::now() < until) bad->pump(50ms);
  EXPECT_TRUE(bad->ws.closed());
  EXPECT_EQ(refusals(counters(), net::WsRefusal::BadMessages), 1u);
  EXPECT_TRUE(eventually([&] { return counters().ws_clients == 1; }));
  EXPECT_TRUE(good->receive(3));
}

// A frame whose declared length is under §3.1's cap but more than the message holds is cut
// (Truncated), not oversized: only a length over the cap is (SPEC.md §11.4).
TEST_F(WsSpectatorTest, FrameLengthIsCheckedAgainstTheControlCap) {
  start();
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  const auto declared = [](uint32_t n) {
    return std::vector<uint8_t>{0x01,
                                static_cast<uint8_t>(n),
                                static_cast<uint8_t>(n >> 8),
                                static_cast<uint8_t>(n >> 16),
                                static_cast<uint8_t>(n >> 24),
                                9};
  };
  const uint64_t cut0 = drops(counters(), Drop::Truncated);
  const uint64_t over0 = drops(counters(), Drop::Oversized);
  EXPECT_TRUE(c->ws.send_message(declared(100 * 1024)));  // between 64 KiB and the cap
  EXPECT_TRUE(eventually([&] { return drops(counters(), Drop::Truncated) == cut0 + 1; }));
  EXPECT_EQ(drops(counters(), Drop::Oversized), over0);
  EXPECT_TRUE(c->ws.send_message(declared(protocol::kMaxFrameBytes + 1)));
  EXPECT_TRUE(eventually([&] { return drops(counters(), Drop::Oversized) == over0 + 1; }));
  EXPECT_TRUE(c->receive(2));
}

// A snapshot part too big for a datagram (the 255th part of a huge full view takes what is
// left) is not sent, and counted, as over UDP; nothing of that snapshot goes out.
TEST_F(WsSpectatorTest, OversizedPartIsDroppedAndCounted) {
  net::ServerConfig config;
  config.budget_bps = 200'000'000;  // the full view is affordable: only its size stops it
  start(config, 60'000);
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  EXPECT_TRUE(eventually([&] { return counters().send_drops > 0; }, 8000ms))
      << "the full view never overflowed its last part";
  const auto until = Clock::now() + 1s;
  while (Clock::now() < until) c->pump(20ms);
  EXPECT_LE(c->ws.largest_message(), 1 + protocol::kMaxDatagramBytes);
  EXPECT_EQ(c->decode_failures, 0u);
}

// A WebSocket session's token opens no UDP stream: its snapshots are on the WebSocket only.
TEST_F(WsSpectatorTest, ItsTokenOpensNoUdpStream) {
  start();
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  RawUdp udp;
  const uint64_t before = drops(counters(), Drop::NotAllowed);
  const auto& w = *c->welcome;
  udp.send_to(server_->port(),
              protocol::write_connect_request(w.session_key, w.session_id, 1, w.token));
  EXPECT_TRUE(wait_drop(*server_, Drop::NotAllowed, before));
  EXPECT_FALSE(udp.recv(300ms).has_value()) << "a Challenge went to the UDP address";
  EXPECT_TRUE(c->receive(3));
}

TEST_F(WsSpectatorTest, ShutdownSaysByeToWebSockets) {
  start();
  auto c = spectator();
  ASSERT_TRUE(c->hello());
  ASSERT_TRUE(c->receive(2));
  publisher_.reset();
  http_.reset();
  server_.reset();
  const auto until = Clock::now() + 3s;
  while (!c->ws.closed() && Clock::now() < until) c->pump(50ms);
  EXPECT_TRUE(c->ws.closed());
  ASSERT_TRUE(c->bye.has_value());
  EXPECT_EQ(c->bye->reason, protocol::ByeReason::ShuttingDown);
}

}  // namespace
}  // namespace throng::test
