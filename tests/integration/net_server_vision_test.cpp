// Remote vision on the server (protocol/SPEC.md §3.2, §3.10): a vision process with the vision
// secret is welcomed and its TrackSets reach the simulation as TracksReceived; wrong or absent
// secrets are refused; other roles' TrackSets are dropped and counted; a vision session lives
// as long as its TCP connection, without UDP. And the TrackSender against real and fake
// servers: delivery, coalescing, reconnecting, giving up on refused credentials. 127.0.0.1,
// ephemeral ports, bounded waits.

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "net_server_raw_client.hpp"
#include "support/scene_builder.hpp"
#include "throng/net/track_sender.hpp"
#include "throng/net/world_bridge.hpp"

namespace throng::test {
namespace {

using protocol::Drop;
using protocol::Role;
using protocol::TrackInfo;
using protocol::TrackSet;
using protocol::TrackState;

constexpr const char* kSecret = "eyes only";

sim::SceneDesc small_scene() {
  return walled_scene("vision test", {{0, 0}, {20, 10}});
}

std::unique_ptr<net::Server> start_server(net::ServerConfig config = {}) {
  const auto scene = small_scene();
  config.bind_address = "127.0.0.1";
  auto s = net::Server::start(config, net::describe_scene(scene), net::quantization_for(scene));
  EXPECT_TRUE(s.ok()) << s.error().message;
  return s.ok() ? std::move(*s) : nullptr;
}

net::ServerConfig vision_config(uint16_t port = 0) {
  net::ServerConfig c;
  c.port = port;
  c.vision_secret = kSecret;
  return c;
}

TrackSet sample_tracks(uint32_t sequence, std::string camera = "cam-1") {
  TrackSet t;
  t.camera = std::move(camera);
  t.sequence = sequence;
  t.capture_unix_us = 1'700'000'000'000'000ull + sequence;
  t.tracks = {{4, TrackState::Confirmed, 3.25f, 4.5f, 0.5f, -0.25f},
              {sequence, TrackState::Lost, 10.0f, 2.0f, 0.0f, 0.0f}};
  return t;
}

// Takes commands until `want` TracksReceived have come (or the deadline).
std::vector<net::TracksReceived> take_tracks(net::Server& s, size_t want, Ms timeout = 3000ms) {
  std::vector<net::TracksReceived> got;
  const auto until = Clock::now() + timeout;
  while (got.size() < want && Clock::now() < until) {
    for (auto& c : s.take_commands()) {
      if (auto* t = std::get_if<net::TracksReceived>(&c)) got.push_back(std::move(*t));
    }
    std::this_thread::sleep_for(2ms);
  }
  return got;
}

bool wait_until(const std::function<bool()>& done, Ms timeout = 5000ms) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return done();
}

uint64_t unix_us() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

const protocol::Quantization& quant() {
  static const protocol::Quantization q = net::quantization_for(small_scene());
  return q;
}

// ---- the server --------------------------------------------------------------------------------

TEST(NetVisionTest, VisionProcessIsWelcomedAndItsTracksArrive) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  RawClient v(server->port(), quant());
  const auto r = v.hello(Role::Vision, kSecret);
  ASSERT_TRUE(r.welcome) << (r.reject ? r.reject->reason : "no answer");
  EXPECT_EQ(r.welcome->role, Role::Vision);
  EXPECT_TRUE(wait_until([&] { return server->counters().clients_by_role[3] == 1; }));
  EXPECT_EQ(server->counters().clients_by_role[0], 0u);

  const uint64_t before = unix_us();
  const TrackSet sent = sample_tracks(7);
  ASSERT_TRUE(v.tcp.send(sent));
  const auto got = take_tracks(*server, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].session, v.session());
  EXPECT_EQ(got[0].tracks, sent);
  EXPECT_GE(got[0].received_unix_us, before);
  EXPECT_LE(got[0].received_unix_us, unix_us());
  EXPECT_EQ(server->counters().track_sets, 1u);
}

// The cameras a vision session's sets name are where an operator's RelearnBackground goes, for
// as long as the session lasts; the command reaches that session and no other.
TEST(NetVisionTest, VisionSessionsCamerasAreKnownAndCommandsReachThem) {
  net::ServerConfig config = vision_config();
  config.operator_secret = "op";
  auto server = start_server(config);
  ASSERT_TRUE(server);
  RawClient a(server->port(), quant());
  RawClient b(server->port(), quant());
  ASSERT_TRUE(a.hello(Role::Vision, kSecret).welcome);
  ASSERT_TRUE(b.hello(Role::Vision, kSecret).welcome);
  EXPECT_TRUE(server->vision_cameras().empty());  // named by TrackSets only
  // Each set waits for the one before it: two connections' frames may arrive in either order.
  const auto name = [&](RawClient& v, uint32_t seq, const char* camera, size_t known) {
    ASSERT_TRUE(v.tcp.send(sample_tracks(seq, camera)));
    ASSERT_TRUE(wait_until([&] { return server->vision_cameras().size() == known; })) << camera;
  };
  name(a, 1, "entrance", 1);
  name(a, 2, "entrance", 1);  // once per name
  name(b, 1, "stage", 2);
  name(a, 3, "balcony", 3);
  EXPECT_EQ(server->vision_cameras(),
            (std::vector<net::VisionCamera>{
                {a.session(), "entrance"}, {b.session(), "stage"}, {a.session(), "balcony"}}));

  protocol::OperatorCommand relearn{4, protocol::OperatorOp::RelearnBackground, 0, 0, 0, "stage"};
  server->send_to_vision(b.session(), relearn);
  const auto got = b.tcp.wait_for<protocol::OperatorCommand>(3000ms);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->op, protocol::OperatorOp::RelearnBackground);
  EXPECT_EQ(got->request_id, 4u);
  EXPECT_EQ(got->text, "stage");
  EXPECT_FALSE(a.tcp.wait_for<protocol::OperatorCommand>(200ms));  // only the one told

  // Not to a session that is no vision process.
  RawClient op(server->port(), quant());
  ASSERT_TRUE(op.hello(Role::Operator, "op").welcome);
  server->send_to_vision(op.session(), relearn);
  EXPECT_FALSE(op.tcp.wait_for<protocol::OperatorCommand>(200ms));

  // A session that ends takes its cameras with it.
  a.tcp.send(protocol::Bye{});
  ASSERT_TRUE(wait_until([&] { return server->vision_cameras().size() == 1; }));
  EXPECT_EQ(server->vision_cameras()[0], (net::VisionCamera{b.session(), "stage"}));
}

// Only camera names are remembered: a name that breaks the rule (an older throng-vision sends
// its URI) is counted BadValue once per session and name, while its tracks still arrive; and
// neither one session nor many can grow the list past the caps.
TEST(NetVisionTest, OnlyCameraNamesAreRememberedAndTheirNumberIsBounded) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  RawClient old(server->port(), quant());
  ASSERT_TRUE(old.hello(Role::Vision, kSecret).welcome);
  for (uint32_t seq = 1; seq <= 3; ++seq)
    ASSERT_TRUE(old.tcp.send(sample_tracks(seq, "v4l2:/dev/video0")));
  ASSERT_TRUE(old.tcp.send(sample_tracks(1, "north gate")));
  ASSERT_TRUE(old.tcp.send(sample_tracks(1, "gate")));
  // A set counted is one whose name the server has considered (same thread, in that order).
  const auto counted = [&](uint64_t sets) {
    return wait_until([&] { return server->counters().track_sets == sets; });
  };
  ASSERT_TRUE(counted(5));
  EXPECT_EQ(server->vision_cameras(), (std::vector<net::VisionCamera>{{old.session(), "gate"}}));
  EXPECT_EQ(drops(server->counters(), Drop::BadValue), 2u);  // one each, not one a set
  EXPECT_EQ(take_tracks(*server, 3).size(), 3u);  // the newest of each camera: all delivered

  // One session: at most kMaxCamerasPerVisionSession names.
  for (size_t k = 0; k < net::kMaxCamerasPerVisionSession + 4; ++k)
    ASSERT_TRUE(old.tcp.send(sample_tracks(2, "cam-" + std::to_string(k))));
  ASSERT_TRUE(counted(5 + net::kMaxCamerasPerVisionSession + 4));
  EXPECT_EQ(server->vision_cameras().size(), net::kMaxCamerasPerVisionSession);

  // Many sessions: at most kMaxVisionCameras in all; a session's camera that did not fit gets
  // in once another session's cameras are gone.
  std::vector<std::unique_ptr<RawClient>> more;
  uint64_t sets = server->counters().track_sets;
  while (more.size() * net::kMaxCamerasPerVisionSession < net::kMaxVisionCameras) {
    more.push_back(std::make_unique<RawClient>(server->port(), quant()));
    ASSERT_TRUE(more.back()->hello(Role::Vision, kSecret).welcome);
    for (size_t k = 0; k < net::kMaxCamerasPerVisionSession; ++k) {
      ASSERT_TRUE(more.back()->tcp.send(sample_tracks(1, "m" + std::to_string(k))));
      ++sets;
    }
    ASSERT_TRUE(counted(sets));  // session by session: the last one is the one cut
  }
  EXPECT_EQ(server->vision_cameras().size(), net::kMaxVisionCameras);
  const auto named = [&](uint32_t session, const std::string& camera) {
    const auto all = server->vision_cameras();
    return std::find(all.begin(), all.end(), net::VisionCamera{session, camera}) != all.end();
  };
  const uint32_t last = more.back()->session();
  EXPECT_FALSE(named(last, "m" + std::to_string(net::kMaxCamerasPerVisionSession - 1)));
  old.tcp.send(protocol::Bye{});
  ASSERT_TRUE(wait_until([&] {
    return server->vision_cameras().size() ==
           net::kMaxVisionCameras - net::kMaxCamerasPerVisionSession;
  }));
  ASSERT_TRUE(more.back()->tcp.send(
      sample_tracks(2, "m" + std::to_string(net::kMaxCamerasPerVisionSession - 1))));
  EXPECT_TRUE(wait_until(
      [&] { return named(last, "m" + std::to_string(net::kMaxCamerasPerVisionSession - 1)); }));
}

TEST(NetVisionTest, WrongOrMissingVisionSecretIsRefused) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  for (const std::string& wrong :
       std::vector<std::string>{"", "eyes", "eyes only!", std::string(kSecret) + "x"}) {
    RawClient v(server->port(), quant());
    const auto r = v.hello(Role::Vision, wrong);
    ASSERT_TRUE(r.reject) << "'" << wrong << "' was let in";
    EXPECT_EQ(r.reject->code, protocol::RejectCode::BadCredentials);
    EXPECT_NE(r.reject->reason.find("vision"), std::string::npos) << r.reject->reason;
  }
  // The operator secret is not the vision secret.
  net::ServerConfig both = vision_config();
  both.operator_secret = "ops";
  auto other = start_server(both);
  ASSERT_TRUE(other);
  RawClient op_as_vision(other->port(), quant());
  EXPECT_TRUE(op_as_vision.hello(Role::Vision, "ops").reject);
  // A server without a vision secret takes no vision process at all, whatever it presents.
  auto closed = start_server();
  ASSERT_TRUE(closed);
  for (const std::string& given : std::vector<std::string>{"", kSecret}) {
    RawClient v(closed->port(), quant());
    const auto r = v.hello(Role::Vision, given);
    ASSERT_TRUE(r.reject);
    EXPECT_EQ(r.reject->code, protocol::RejectCode::BadCredentials);
    EXPECT_NE(r.reject->reason.find("no vision"), std::string::npos) << r.reject->reason;
  }
  EXPECT_EQ(closed->counters().clients, 0u);
}

TEST(NetVisionTest, TrackSetsFromOtherRolesAreDroppedAndCounted) {
  net::ServerConfig config = vision_config();
  config.operator_secret = "ops";
  auto server = start_server(config);
  ASSERT_TRUE(server);
  uint64_t dropped = 0;
  for (const Role role : {Role::Spectator, Role::Player, Role::Operator}) {
    RawClient c(server->port(), quant());
    ASSERT_TRUE(c.hello(role, role == Role::Operator ? "ops" : "").welcome);
    ASSERT_TRUE(c.tcp.send(sample_tracks(1)));
    ASSERT_TRUE(wait_drop(*server, Drop::NotVision, dropped));
    dropped = drops(server->counters(), Drop::NotVision);
  }
  EXPECT_EQ(dropped, 3u);
  EXPECT_TRUE(take_tracks(*server, 1, 200ms).empty());
  EXPECT_EQ(server->counters().track_sets, 0u);
}

TEST(NetVisionTest, VisionSessionOutlivesTheUdpTimeoutsAndNeverStreams) {
  net::ServerConfig config = vision_config();
  config.handshake_timeout_s = 0.3;
  config.udp_timeout_s = 0.3;
  auto server = start_server(config);
  ASSERT_TRUE(server);
  RawClient v(server->port(), quant());
  ASSERT_TRUE(v.hello(Role::Vision, kSecret).welcome);
  RawClient spectator(server->port(), quant());  // the control: it does time out
  ASSERT_TRUE(spectator.hello(Role::Spectator).welcome);
  EXPECT_TRUE(spectator.tcp.wait_closed(3000ms));
  std::this_thread::sleep_for(700ms);  // more than twice both timeouts
  const auto c = server->counters();
  EXPECT_EQ(c.clients, 1u);
  EXPECT_EQ(c.clients_by_role[3], 1u);
  EXPECT_EQ(c.clients_by_role[0], 0u);
  ASSERT_TRUE(v.tcp.send(sample_tracks(2)));
  EXPECT_EQ(take_tracks(*server, 1).size(), 1u);
  // Its token opens no UDP session: no Challenge, so no snapshots either.
  const uint64_t before = drops(server->counters(), Drop::NotAllowed);
  v.send(v.connect_request());
  EXPECT_TRUE(wait_drop(*server, Drop::NotAllowed, before));
  EXPECT_FALSE(v.udp.recv(200ms).has_value());
  EXPECT_EQ(server->counters().streaming, 0u);
  EXPECT_FALSE(v.tcp.wait_closed(100ms));
}

TEST(NetVisionTest, NewestSetPerCameraWinsUntilTheSimulationTakesIt) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  RawClient v(server->port(), quant());
  ASSERT_TRUE(v.hello(Role::Vision, kSecret).welcome);
  for (uint32_t seq = 1; seq <= 3; ++seq) ASSERT_TRUE(v.tcp.send(sample_tracks(seq, "a")));
  ASSERT_TRUE(v.tcp.send(sample_tracks(10, "b")));
  ASSERT_TRUE(wait_until([&] { return server->counters().track_sets == 4; }));
  const auto got = take_tracks(*server, 2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].tracks, sample_tracks(3, "a"));  // first camera first, its newest set
  EXPECT_EQ(got[1].tracks, sample_tracks(10, "b"));
  EXPECT_EQ(server->counters().track_sets_coalesced, 2u);
  EXPECT_TRUE(take_tracks(*server, 1, 100ms).empty());  // taken: nothing left over
}

// ---- the TrackSender --------------------------------------------------------------------------

net::TrackSenderOptions sender_options(uint16_t port, std::string secret = kSecret) {
  net::TrackSenderOptions o;
  o.host = "127.0.0.1";
  o.port = port;
  o.name = "test-vision";
  o.secret = std::move(secret);
  o.backoff_min_s = 0.05;
  o.backoff_max_s = 0.2;
  return o;
}

TEST(TrackSenderTest, DeliversTrackSetsToTheServer) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  auto sender = net::TrackSender::start(sender_options(server->port()));
  ASSERT_TRUE(sender.ok()) << sender.error().message;
  auto& s = **sender;
  ASSERT_TRUE(wait_until([&] { return s.status().connected; })) << s.status().last_error;
  for (uint32_t seq = 1; seq <= 5; ++seq) {
    s.send(sample_tracks(seq));
    const auto got = take_tracks(*server, 1);
    ASSERT_EQ(got.size(), 1u) << seq;
    EXPECT_EQ(got[0].tracks, sample_tracks(seq));
    EXPECT_EQ(got[0].session, s.status().session_id);
  }
  EXPECT_TRUE(wait_until([&] { return s.status().sent == 5; }));
  EXPECT_EQ(s.status().coalesced, 0u);
  EXPECT_EQ(s.status().reconnects, 0u);
  s.stop();  // says Bye: the server forgets the session
  EXPECT_TRUE(wait_until([&] { return server->counters().clients == 0; }));
}

// A listening socket that plays the server by hand: accepts, and answers when told to.
class FakeServer {
public:
  FakeServer() {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a = make_addr("127.0.0.1", 0);
    ::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a);
    ::listen(listen_fd_, 4);
    socklen_t len = sizeof a;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~FakeServer() {
    if (fd_ >= 0) ::close(fd_);
    ::close(listen_fd_);
  }
  [[nodiscard]] uint16_t port() const { return port_; }
  bool accept(Ms timeout) {
    if (poll_in(listen_fd_, timeout) <= 0) return false;
    fd_ = ::accept(listen_fd_, nullptr, nullptr);
    return fd_ >= 0;
  }
  void send(const protocol::ControlMessage& m) {
    const auto f = protocol::encode_frame(m);
    ASSERT_EQ(::send(fd_, f.data(), f.size(), MSG_NOSIGNAL), static_cast<ssize_t>(f.size()));
  }
  std::optional<protocol::ControlMessage> next(Ms timeout) {
    const auto until = Clock::now() + timeout;
    for (;;) {
      while (auto m = parser_.next()) {
        if (*m) return std::move(**m);
      }
      const auto left = std::chrono::duration_cast<Ms>(until - Clock::now());
      if (left.count() <= 0 || poll_in(fd_, left) <= 0) return std::nullopt;
      uint8_t buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return std::nullopt;
      parser_.feed(std::span<const uint8_t>(buf, static_cast<size_t>(n)));
    }
  }

private:
  int listen_fd_ = -1;
  int fd_ = -1;
  uint16_t port_ = 0;
  protocol::FrameParser parser_;
};

// A command the server forwards reaches the vision process's handler; nothing is answered.
TEST(TrackSenderTest, CommandsFromTheServerReachTheHandler) {
  FakeServer fake;
  std::mutex mutex;
  std::vector<protocol::OperatorCommand> got;
  auto options = sender_options(fake.port());
  options.on_command = [&](const protocol::OperatorCommand& c) {
    const std::lock_guard lock(mutex);
    got.push_back(c);
  };
  auto sender = net::TrackSender::start(options);
  ASSERT_TRUE(sender.ok()) << sender.error().message;
  auto& s = **sender;
  ASSERT_TRUE(fake.accept(3000ms));
  const auto hello = fake.next(3000ms);
  ASSERT_TRUE(hello && std::holds_alternative<protocol::Hello>(*hello));
  // Before the Welcome the connection is nobody's to command.
  fake.send(protocol::OperatorCommand{1, protocol::OperatorOp::RelearnBackground, 0, 0, 0, "x"});
  protocol::Welcome w;
  w.session_id = 9;
  w.role = Role::Vision;
  w.scene.max_x = w.scene.max_y = 10;
  fake.send(w);
  ASSERT_TRUE(wait_until([&] { return s.status().connected; }));
  fake.send(protocol::OperatorCommand{2, protocol::OperatorOp::RelearnBackground, 0, 0, 0, "x"});
  ASSERT_TRUE(wait_until([&] { return s.status().commands == 1; }));
  {
    const std::lock_guard lock(mutex);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].request_id, 2u);
    EXPECT_EQ(got[0].text, "x");
  }
  EXPECT_TRUE(s.status().connected);
  EXPECT_FALSE(fake.next(200ms));  // no answer
  s.stop();
}

TEST(TrackSenderTest, NewestSetReplacesOneNotYetWritten) {
  FakeServer fake;
  auto sender = net::TrackSender::start(sender_options(fake.port()));
  ASSERT_TRUE(sender.ok());
  auto& s = **sender;
  ASSERT_TRUE(fake.accept(3000ms));
  const auto hello = fake.next(3000ms);
  ASSERT_TRUE(hello);
  const auto* h = std::get_if<protocol::Hello>(&*hello);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->role, Role::Vision);
  EXPECT_EQ(h->credentials, kSecret);
  EXPECT_EQ(h->name, "test-vision");
  // No Welcome yet: nothing may be written, and each set replaces the one before.
  for (uint32_t seq = 1; seq <= 10; ++seq) s.send(sample_tracks(seq));
  EXPECT_EQ(s.status().coalesced, 9u);
  EXPECT_FALSE(fake.next(100ms).has_value());
  protocol::Welcome w;
  w.session_id = 42;
  w.role = Role::Vision;
  w.scene.max_x = w.scene.max_y = 1;
  fake.send(w);
  const auto first = fake.next(3000ms);
  ASSERT_TRUE(first);
  const auto* t = std::get_if<TrackSet>(&*first);
  ASSERT_TRUE(t);
  EXPECT_EQ(*t, sample_tracks(10));  // only the newest went out
  EXPECT_TRUE(wait_until([&] { return s.status().sent == 1; }));
  EXPECT_TRUE(s.status().connected);
  EXPECT_EQ(s.status().session_id, 42u);
  // Events and stats from the server are ignored, not mistaken for trouble.
  fake.send(protocol::ServerStats{});
  fake.send(protocol::Event{protocol::EventKind::Notice, 1, 0, 0, "hello viewers"});
  s.send(sample_tracks(11));
  const auto second = fake.next(3000ms);
  ASSERT_TRUE(second && std::holds_alternative<TrackSet>(*second));
  EXPECT_EQ(std::get<TrackSet>(*second).sequence, 11u);
  EXPECT_TRUE(s.status().connected);
}

TEST(TrackSenderTest, ReconnectsAfterTheServerRestarts) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  const uint16_t port = server->port();
  auto sender = net::TrackSender::start(sender_options(port));
  ASSERT_TRUE(sender.ok());
  auto& s = **sender;
  ASSERT_TRUE(wait_until([&] { return s.status().connected; })) << s.status().last_error;
  s.send(sample_tracks(1));
  ASSERT_EQ(take_tracks(*server, 1).size(), 1u);

  server.reset();  // goes away (Bye ShuttingDown)
  ASSERT_TRUE(wait_until([&] { return !s.status().connected; }));
  EXPECT_FALSE(s.status().last_error.empty());
  s.send(sample_tracks(2));            // waits for the next connection
  std::this_thread::sleep_for(300ms);  // some attempts fail while nobody listens
  EXPECT_FALSE(s.status().fatal);

  server = start_server(vision_config(port));
  ASSERT_TRUE(server);
  ASSERT_TRUE(wait_until([&] { return s.status().connected; })) << s.status().last_error;
  EXPECT_EQ(s.status().reconnects, 1u);
  EXPECT_GE(s.status().failed_attempts, 1u);
  const auto got = take_tracks(*server, 1);  // the set sent while disconnected
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].tracks, sample_tracks(2));
  s.send(sample_tracks(3));
  const auto more = take_tracks(*server, 1);
  ASSERT_EQ(more.size(), 1u);
  EXPECT_EQ(more[0].tracks.sequence, 3u);
}

TEST(TrackSenderTest, RefusedCredentialsStopTheSenderForGood) {
  auto server = start_server(vision_config());
  ASSERT_TRUE(server);
  auto sender = net::TrackSender::start(sender_options(server->port(), "guess"));
  ASSERT_TRUE(sender.ok());
  auto& s = **sender;
  ASSERT_TRUE(wait_until([&] { return s.status().fatal; }));
  const auto st = s.status();
  EXPECT_FALSE(st.connected);
  EXPECT_EQ(st.welcomes, 0u);
  EXPECT_NE(st.last_error.find("refused"), std::string::npos) << st.last_error;
  EXPECT_NE(st.last_error.find("vision credentials"), std::string::npos) << st.last_error;
  const uint64_t attempts = st.failed_attempts;
  std::this_thread::sleep_for(400ms);  // twice the longest backoff: no more attempts
  EXPECT_EQ(s.status().failed_attempts, attempts);
  s.send(sample_tracks(1));
  EXPECT_TRUE(take_tracks(*server, 1, 100ms).empty());
}

TEST(TrackSenderTest, OptionsThatCanNeverWorkAreErrors) {
  EXPECT_FALSE(net::TrackSender::start(sender_options(0)).ok());
  auto no_host = sender_options(7777);
  no_host.host.clear();
  EXPECT_FALSE(net::TrackSender::start(no_host).ok());
  auto backwards = sender_options(7777);
  backwards.backoff_min_s = 2;
  backwards.backoff_max_s = 1;
  EXPECT_FALSE(net::TrackSender::start(backwards).ok());
}

}  // namespace
}  // namespace throng::test
