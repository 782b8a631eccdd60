// The server against hostile and broken clients (issue 3, "Security"): each attack is
// refused, counted under its protocol::Drop reason, and a well-behaved client on the same
// server keeps receiving snapshots throughout. Servers listen on 127.0.0.1, port 0.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "net_server_raw_client.hpp"
#include "throng/protocol/crypto.hpp"
#include "throng/protocol/version.hpp"

namespace throng::test {
namespace {

using protocol::Drop;
using protocol::Role;

class NetSecurityTest : public ::testing::Test {
protected:
  void start(net::ServerConfig config = {}) {
    config.bind_address = "127.0.0.1";
    config.port = 0;
    auto s = net::Server::start(config, test_scene(), quant_);
    ASSERT_TRUE(s.ok()) << s.error().message;
    server_ = std::move(*s);
    publisher_ = std::make_unique<Publisher>(*server_, quant_, 200);
    good_ = std::make_unique<StreamingClient>(server_->port(), quant_);
    ASSERT_TRUE(good_->ok()) << "the good client could not connect";
    ASSERT_TRUE(good_->receives(3)) << "the good client receives no snapshots";
  }
  void TearDown() override {
    if (good_) {
      // Through every attack, the good client kept streaming and decoding.
      EXPECT_TRUE(good_->receives(3)) << "the good client stopped receiving";
      EXPECT_EQ(good_->decode_failures(), 0u);
    }
    good_.reset();
    publisher_.reset();
    server_.reset();
  }
  uint64_t count(Drop d) const { return drops(server_->counters(), d); }
  uint16_t port() const { return server_->port(); }

  // A client past Hello (holding a session key) but not yet past the UDP handshake.
  std::unique_ptr<RawClient> welcomed(Role role = Role::Spectator, const char* ip = "127.0.0.1") {
    auto c = std::make_unique<RawClient>(port(), quant_, ip);
    const auto r = c->hello(role);
    EXPECT_TRUE(r.welcome.has_value());
    return c;
  }
  std::unique_ptr<RawClient> streaming(Role role = Role::Spectator) {
    auto c = welcomed(role);
    EXPECT_TRUE(c->handshake());
    return c;
  }

  protocol::Quantization quant_ = test_quantization();
  std::unique_ptr<net::Server> server_;
  std::unique_ptr<Publisher> publisher_;
  std::unique_ptr<StreamingClient> good_;
};

TEST_F(NetSecurityTest, GoodClientCompletesHandshakeAndDecodesWhatWasPublished) {
  start();
  RawClient c(port(), quant_);
  const auto r = c.hello(Role::Spectator);
  ASSERT_TRUE(r.welcome) << (r.reject ? r.reject->reason : "no answer");
  EXPECT_NE(r.welcome->session_id, 0u);
  EXPECT_EQ(r.welcome->udp_port, port());
  EXPECT_EQ(r.welcome->tick_rate, 60);
  EXPECT_EQ(r.welcome->snapshot_rate, 30);
  EXPECT_EQ(r.welcome->budget_bps, 2'000'000u);
  EXPECT_EQ(r.welcome->scene.name, "net test");
  EXPECT_GT(r.welcome->token_expiry_unix_ms, now_us() / 1000);
  ASSERT_TRUE(c.handshake());
  // Every complete snapshot decodes to the view published at its tick (positions exactly),
  // most of them as deltas against a baseline the client acknowledged.
  int matched = 0;
  const auto until = Clock::now() + 10s;
  while (matched < 30 && Clock::now() < until) {
    if (!c.pump(100ms)) continue;
    const auto published = publisher_->view_at(c.latest->tick);
    ASSERT_TRUE(published) << "tick " << c.latest->tick;
    // The crowd walks circles at 0.75 m/s, turning 0.5 rad/s: the derived velocities lag
    // behind by a few centimetres per second.
    ASSERT_EQ(compare_views(*c.latest, *published, 0.25f), "") << "tick " << c.latest->tick;
    EXPECT_EQ(c.latest->tick % 2, 0u) << "60 Hz ticks, 30 Hz snapshots";
    ++matched;
  }
  EXPECT_EQ(matched, 30);
  EXPECT_EQ(c.decode_failures, 0u);
  EXPECT_GE(c.full_snapshots, 1u);
  EXPECT_LT(c.full_snapshots, c.snapshots) << "never a delta: acks are not used";
  EXPECT_EQ(server_->counters().streaming, 2u);
}

TEST_F(NetSecurityTest, EncryptedSnapshotsDecode) {
  net::ServerConfig config;
  config.encrypt = true;
  start(config);  // the good client decodes sealed snapshots throughout (TearDown checks)
  RawClient c(port(), quant_);
  const auto r = c.hello(Role::Spectator);
  ASSERT_TRUE(r.welcome);
  EXPECT_TRUE(r.welcome->encrypted);
  ASSERT_TRUE(c.handshake());
  const auto until = Clock::now() + 5s;
  while (c.snapshots < 20 && Clock::now() < until) c.pump(100ms);
  EXPECT_GE(c.snapshots, 20u);
  EXPECT_EQ(c.decode_failures, 0u);
  EXPECT_EQ(c.bad_datagrams, 0u);
  // A sealed snapshot does not open as a plain one: the bytes on the wire are not the part.
  RawClient plain(port(), quant_);
  ASSERT_TRUE(plain.hello(Role::Spectator).welcome);
  plain.welcome->encrypted = false;  // pretend
  ASSERT_TRUE(plain.handshake());
  for (int i = 0; i < 10; ++i) plain.pump(100ms);
  EXPECT_EQ(plain.snapshots, 0u);
}

TEST_F(NetSecurityTest, ForgedTokenIsRefused) {
  start();
  auto c = welcomed();
  const uint64_t before = count(Drop::BadToken);
  // A valid MAC (the attacker holds its own session key) over a token it altered.
  auto token = c->welcome->token;
  token[20] ^= 0x01;
  c->send(protocol::write_connect_request(c->key(), c->session(), c->next_packet++, token));
  // A token made up from nothing.
  std::array<uint8_t, protocol::kTokenBytes> random{};
  protocol::random_bytes(random);
  c->send(protocol::write_connect_request(c->key(), c->session(), c->next_packet++, random));
  ASSERT_TRUE(wait_drop(*server_, Drop::BadToken, before + 1));
  EXPECT_FALSE(c->udp.recv(200ms)) << "a forged token earned a Challenge";
  EXPECT_EQ(c->udp.bytes_received, 0u);
}

TEST_F(NetSecurityTest, ExpiredTokenIsRefused) {
  net::ServerConfig config;
  config.token_lifetime_s = 0.3;
  start(config);
  auto c = welcomed();
  std::this_thread::sleep_for(600ms);
  const uint64_t before = count(Drop::ExpiredToken);
  c->send(c->connect_request());
  ASSERT_TRUE(wait_drop(*server_, Drop::ExpiredToken, before));
  EXPECT_FALSE(c->udp.recv(200ms)) << "an expired token earned a Challenge";
}

TEST_F(NetSecurityTest, TokenFromAnotherAddressIsRefused) {
  start();
  // TCP from 127.0.0.1 (the token names it), UDP from 127.0.0.2.
  auto c = welcomed(Role::Spectator, "127.0.0.2");
  ASSERT_TRUE(c->udp.bound()) << "cannot bind 127.0.0.2";
  const uint64_t before = count(Drop::WrongAddress);
  c->send(c->connect_request());
  ASSERT_TRUE(wait_drop(*server_, Drop::WrongAddress, before));
  EXPECT_FALSE(c->udp.recv(200ms)) << "a token from another address earned a Challenge";
}

TEST_F(NetSecurityTest, ReplayedAndStaleClientUpdatesAreRefused) {
  start();
  auto c = streaming();
  protocol::ClientUpdate u;
  const auto first = c->client_update(u);
  c->send(first);
  const uint64_t before = count(Drop::Replayed);
  c->send(first);  // the same datagram again
  ASSERT_TRUE(wait_drop(*server_, Drop::Replayed, before));
  // Far behind the replay window: packet number 1 after 300 newer ones.
  for (int i = 0; i < 300; ++i) c->send(c->client_update(u));
  const uint64_t before_old = count(Drop::Replayed);
  c->send(protocol::write_client_update(c->key(), c->session(), 1, u));
  ASSERT_TRUE(wait_drop(*server_, Drop::Replayed, before_old));
}

TEST_F(NetSecurityTest, BadMacAndUnknownSessionAreRefused) {
  start();
  auto c = streaming();
  auto d = c->client_update({});
  d.back() ^= 0x80;
  const uint64_t bad_mac = count(Drop::BadMac);
  c->send(d);
  ASSERT_TRUE(wait_drop(*server_, Drop::BadMac, bad_mac));
  // A valid-looking update for a session nobody has.
  const uint64_t unknown = count(Drop::UnknownSession);
  c->send(protocol::write_client_update(c->key(), c->session() ^ 0x5a5a5a5a, 1, {}));
  ASSERT_TRUE(wait_drop(*server_, Drop::UnknownSession, unknown));
  // An update before the handshake: the session exists but has not proven its address.
  auto w = welcomed();
  const uint64_t early = count(Drop::UnknownSession);
  w->send(w->client_update({}));
  ASSERT_TRUE(wait_drop(*server_, Drop::UnknownSession, early));
}

TEST_F(NetSecurityTest, GarbageAndTruncatedDatagramsAreCounted) {
  start();
  auto c = streaming();
  RawUdp junk;
  const uint64_t truncated = count(Drop::Truncated);
  const uint64_t bad_type = count(Drop::BadType);
  const uint64_t bad_mac = count(Drop::BadMac);
  const std::vector<uint8_t> tiny{0x05, 0x01, 0x02};  // shorter than any header
  junk.send_to(port(), tiny);
  std::vector<uint8_t> wrong_type(64, 0);
  wrong_type[0] = 0x7f;
  junk.send_to(port(), wrong_type);
  // A real update cut short: its MAC no longer covers what arrives.
  auto cut = c->client_update({});
  cut.resize(cut.size() - 5);
  c->send(cut);
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    std::vector<uint8_t> g(1 + rng() % 1200);
    for (auto& b : g) b = static_cast<uint8_t>(rng());
    junk.send_to(port(), g);
  }
  ASSERT_TRUE(wait_drop(*server_, Drop::Truncated, truncated));
  ASSERT_TRUE(wait_drop(*server_, Drop::BadType, bad_type));
  ASSERT_TRUE(wait_drop(*server_, Drop::BadMac, bad_mac));
  EXPECT_FALSE(junk.recv(100ms)) << "garbage got an answer";
}

TEST_F(NetSecurityTest, OversizedDatagramsAreCounted) {
  start();
  auto c = streaming();
  const uint64_t before = count(Drop::Oversized);
  // Well-formed apart from its size: a header, then padding past 1200 bytes.
  auto d = c->client_update({});
  d.resize(1300, 0);
  c->send(d);
  std::vector<uint8_t> huge(3000, 0x05);  // beyond the receive buffer: arrives truncated
  c->send(huge);
  ASSERT_TRUE(wait_drop(*server_, Drop::Oversized, before + 1));
}

TEST_F(NetSecurityTest, OversizedTcpFrameClosesThatConnection) {
  start();
  RawTcp tcp(port());
  ASSERT_TRUE(tcp.connected());
  const uint64_t before = count(Drop::Oversized);
  const uint32_t len = protocol::kMaxFrameBytes + 1;
  const uint8_t prefix[5] = {static_cast<uint8_t>(len), static_cast<uint8_t>(len >> 8),
                             static_cast<uint8_t>(len >> 16), static_cast<uint8_t>(len >> 24), 1};
  ASSERT_TRUE(tcp.send_bytes(prefix));
  ASSERT_TRUE(wait_drop(*server_, Drop::Oversized, before));
  EXPECT_TRUE(tcp.wait_closed(3000ms)) << "the server kept an unframeable stream open";
}

TEST_F(NetSecurityTest, VersionMismatchIsRejectedNamingBothVersions) {
  start();
  RawClient c(port(), quant_);
  const uint64_t before = count(Drop::BadVersion);
  const auto r = c.hello(Role::Spectator, {}, 99);
  ASSERT_TRUE(r.reject) << "no Reject";
  EXPECT_EQ(r.reject->code, protocol::RejectCode::VersionMismatch);
  EXPECT_NE(r.reject->reason.find("99"), std::string::npos) << r.reject->reason;
  EXPECT_NE(r.reject->reason.find(std::to_string(protocol::kProtocolVersion)), std::string::npos)
      << r.reject->reason;
  EXPECT_GT(count(Drop::BadVersion), before);
  EXPECT_TRUE(c.tcp.wait_closed(3000ms));
}

TEST_F(NetSecurityTest, SpectatorInputIsNotAllowed) {
  start();
  auto c = streaming(Role::Spectator);
  const uint64_t before = count(Drop::NotAllowed);
  protocol::ClientUpdate u;
  u.input = protocol::ClientInput{32767, 0, 0};
  c->send(c->client_update(u));
  ASSERT_TRUE(wait_drop(*server_, Drop::NotAllowed, before));
  for (const auto& cmd : server_->take_commands()) {
    EXPECT_FALSE(std::holds_alternative<net::PlayerInput>(cmd))
        << "a spectator's input got through";
  }
  // A player's input does get through, once per take.
  auto p = streaming(Role::Player);
  p->send(p->client_update(u));
  bool seen = false;
  const auto until = Clock::now() + 3s;
  while (!seen && Clock::now() < until) {
    for (const auto& cmd : server_->take_commands()) {
      if (const auto* in = std::get_if<net::PlayerInput>(&cmd)) {
        seen = in->session == p->session() && in->input.move_x == 32767;
      }
    }
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(seen);
}

TEST_F(NetSecurityTest, OperatorCredentialsAreChecked) {
  net::ServerConfig config;
  config.operator_secret = "correct horse";
  start(config);
  const uint64_t before = count(Drop::NotAllowed);
  for (const std::string wrong : {"", "correct hors", "correct horse!", "x"}) {
    RawClient c(port(), quant_);
    const auto r = c.hello(Role::Operator, wrong);
    ASSERT_TRUE(r.reject) << "'" << wrong << "' was accepted";
    EXPECT_EQ(r.reject->code, protocol::RejectCode::BadCredentials);
  }
  EXPECT_EQ(count(Drop::NotAllowed), before + 4);
  RawClient op(port(), quant_);
  ASSERT_TRUE(op.hello(Role::Operator, "correct horse").welcome);
  // A spectator's operator command is answered with an error, counted, never forwarded.
  RawClient spectator(port(), quant_);
  ASSERT_TRUE(spectator.hello(Role::Spectator).welcome);
  protocol::OperatorCommand cmd;
  cmd.request_id = 42;
  cmd.op = protocol::OperatorOp::Pause;
  spectator.tcp.send(cmd);
  const auto result = spectator.tcp.wait_for<protocol::OperatorResult>(3000ms);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->request_id, 42u);
  EXPECT_FALSE(result->ok);
  EXPECT_EQ(count(Drop::NotAllowed), before + 5);
  op.tcp.send(cmd);
  bool forwarded = false;
  const auto until = Clock::now() + 3s;
  while (!forwarded && Clock::now() < until) {
    for (const auto& c : server_->take_commands()) {
      if (const auto* r = std::get_if<net::OperatorRequest>(&c)) {
        EXPECT_EQ(r->session, op.session()) << "only the operator's command may arrive";
        forwarded = r->command.request_id == 42;
      }
    }
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(forwarded);
}

TEST_F(NetSecurityTest, NoAmplificationBeforeTheAddressIsProven) {
  start();
  auto c = welcomed();
  // Everything an unproven address can provoke: connect requests (good, repeated, broken),
  // premature responses and updates, garbage. Bytes back never exceed bytes sent.
  for (int round = 0; round < 20; ++round) {
    c->send(c->connect_request());
    c->send(protocol::write_challenge_response(c->key(), c->session(), c->next_packet++, {}));
    c->send(c->client_update({}));
    std::vector<uint8_t> g(40, static_cast<uint8_t>(round));
    c->send(g);
    std::this_thread::sleep_for(10ms);
  }
  while (c->udp.recv(200ms)) {
  }
  EXPECT_GT(c->udp.bytes_received, 0u) << "the good ConnectRequests got no Challenge at all";
  EXPECT_LE(c->udp.bytes_received, c->udp.bytes_sent);
  // At most one Challenge per 100 ms: 20 requests over ~200 ms earn a handful.
  EXPECT_LE(c->udp.bytes_received, 45u * 6u);
}

TEST_F(NetSecurityTest, SlowTcpReaderIsDisconnectedWhileOthersStream) {
  net::ServerConfig config;
  config.tcp_queue_bytes = 64 * 1024;
  start(config);
  RawClient slow(port(), quant_, "127.0.0.1", 4096);
  ASSERT_TRUE(slow.hello(Role::Spectator).welcome);
  // The slow client never reads again. Events fill its socket, then its queue.
  protocol::Event e;
  e.kind = protocol::EventKind::Notice;
  e.text = std::string(1000, 'x');
  const auto until = Clock::now() + 20s;
  while (server_->counters().slow_disconnects == 0 && Clock::now() < until) {
    // About 4 MB/s: far more than the slow client takes, far less than the good one can.
    for (int i = 0; i < 20; ++i) server_->publish_event(e);
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(server_->counters().slow_disconnects, 1u) << "the slow reader was never dropped";
  EXPECT_TRUE(good_->receives(5)) << "the others stalled with it";
  EXPECT_EQ(server_->counters().clients, 1u);
}

TEST_F(NetSecurityTest, HandshakeTimeoutSaysBye) {
  net::ServerConfig config;
  config.handshake_timeout_s = 0.3;
  start(config);
  RawClient c(port(), quant_);
  ASSERT_TRUE(c.hello(Role::Spectator).welcome);
  const auto bye = c.tcp.wait_for<protocol::Bye>(3000ms);
  ASSERT_TRUE(bye);
  EXPECT_EQ(bye->reason, protocol::ByeReason::Timeout);
  EXPECT_TRUE(c.tcp.wait_closed(3000ms));
}

TEST_F(NetSecurityTest, FullServerRejects) {
  net::ServerConfig config;
  config.max_clients = 1;  // the good client
  start(config);
  RawClient c(port(), quant_);
  const auto r = c.hello(Role::Spectator);
  ASSERT_TRUE(r.reject);
  EXPECT_EQ(r.reject->code, protocol::RejectCode::ServerFull);
}

TEST_F(NetSecurityTest, ShutdownSaysByeToEveryone) {
  start();
  auto c = streaming();
  good_.reset();
  publisher_.reset();
  server_.reset();
  const auto bye = c->tcp.wait_for<protocol::Bye>(3000ms);
  ASSERT_TRUE(bye);
  EXPECT_EQ(bye->reason, protocol::ByeReason::ShuttingDown);
  // And over UDP, for clients whose TCP is backed up.
  bool udp_bye = false;
  while (!udp_bye && c->pump(500ms)) {
  }
  for (int i = 0; i < 100 && !c->disconnected; ++i) c->pump(20ms);
  udp_bye = c->disconnected;
  EXPECT_TRUE(udp_bye);
}

}  // namespace
}  // namespace throng::test
