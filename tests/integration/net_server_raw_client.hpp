#pragma once
// A minimal client for testing the server from outside: BSD sockets and the protocol library
// only (no client library), so tests can do what a well-behaved client would not: send forged
// tokens, replay datagrams, stop reading. Every wait is bounded by a timeout.
//
// Also a test fixture: a Server on 127.0.0.1, port 0, with a thread publishing a small moving
// crowd at 60 Hz, and the views it published, so a client can check what it decoded.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "throng/net/server.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/sequence.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::test {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using Ms = std::chrono::milliseconds;

inline sockaddr_in make_addr(const char* ip, uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  inet_pton(AF_INET, ip, &a.sin_addr);
  return a;
}

inline int poll_in(int fd, Ms timeout) {
  pollfd p{fd, POLLIN, 0};
  const int n = ::poll(&p, 1, static_cast<int>(timeout.count()));
  return n;
}

// ---- TCP -----------------------------------------------------------------------------------

class RawTcp {
public:
  // rcvbuf > 0: a small receive buffer (set before connecting, so the window stays small).
  explicit RawTcp(uint16_t port, int rcvbuf = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    const sockaddr_in a = make_addr("127.0.0.1", port);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    const int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~RawTcp() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawTcp(const RawTcp&) = delete;
  RawTcp& operator=(const RawTcp&) = delete;

  [[nodiscard]] bool connected() const { return connected_; }
  [[nodiscard]] bool eof() const { return eof_; }
  [[nodiscard]] int fd() const { return fd_; }

  bool send_bytes(std::span<const uint8_t> b) {
    size_t done = 0;
    while (done < b.size()) {
      const ssize_t n = ::send(fd_, b.data() + done, b.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += static_cast<size_t>(n);
    }
    return true;
  }
  bool send(const protocol::ControlMessage& m) { return send_bytes(protocol::encode_frame(m)); }

  // Reads whatever is there within `timeout` into the parser; false on EOF/error.
  bool read_some(Ms timeout) {
    if (eof_) return false;
    if (poll_in(fd_, timeout) <= 0) return true;
    uint8_t buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    parser_.feed(std::span<const uint8_t>(buf, static_cast<size_t>(n)));
    return true;
  }

  // The next message, or nullopt at the deadline or EOF.
  std::optional<protocol::ControlMessage> next(Ms timeout) {
    const auto until = Clock::now() + timeout;
    for (;;) {
      while (auto m = parser_.next()) {
        if (*m) return std::move(**m);
      }
      const auto left = std::chrono::duration_cast<Ms>(until - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      if (!read_some(left)) {
        while (auto m = parser_.next()) {
          if (*m) return std::move(**m);
        }
        return std::nullopt;
      }
    }
  }

  // The next message of type T; others are kept in seen().
  template <class T>
  std::optional<T> wait_for(Ms timeout) {
    const auto until = Clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<Ms>(until - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto m = next(left);
      if (!m) return std::nullopt;
      if (auto* t = std::get_if<T>(&*m)) return std::move(*t);
      seen_.push_back(std::move(*m));
    }
  }

  // True once the peer has closed (EOF or reset) within `timeout`.
  bool wait_closed(Ms timeout) {
    const auto until = Clock::now() + timeout;
    while (!eof_ && Clock::now() < until) {
      read_some(std::chrono::duration_cast<Ms>(until - Clock::now()));
      while (auto m = parser_.next()) {
        if (*m) seen_.push_back(std::move(**m));
      }
    }
    return eof_;
  }

  std::vector<protocol::ControlMessage>& seen() { return seen_; }

private:
  int fd_ = -1;
  bool connected_ = false;
  bool eof_ = false;
  protocol::FrameParser parser_;
  std::vector<protocol::ControlMessage> seen_;
};

// ---- UDP -----------------------------------------------------------------------------------

class RawUdp {
public:
  explicit RawUdp(const char* bind_ip = "127.0.0.1") {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    const sockaddr_in a = make_addr(bind_ip, 0);
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    const int big = 4 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  }
  ~RawUdp() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawUdp(const RawUdp&) = delete;
  RawUdp& operator=(const RawUdp&) = delete;

  [[nodiscard]] bool bound() const { return bound_; }
  [[nodiscard]] int fd() const { return fd_; }

  void send_to(uint16_t port, std::span<const uint8_t> bytes) {
    const sockaddr_in a = make_addr("127.0.0.1", port);
    const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0,
                               reinterpret_cast<const sockaddr*>(&a), sizeof a);
    if (n > 0) bytes_sent += static_cast<uint64_t>(n);
  }

  std::optional<std::vector<uint8_t>> recv(Ms timeout) {
    if (poll_in(fd_, timeout) <= 0) return std::nullopt;
    std::vector<uint8_t> buf(65536);
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
    if (n < 0) return std::nullopt;
    buf.resize(static_cast<size_t>(n));
    bytes_received += buf.size();
    return buf;
  }

  uint64_t bytes_sent = 0, bytes_received = 0;

private:
  int fd_ = -1;
  bool bound_ = false;
};

// ---- A client ------------------------------------------------------------------------------

struct HelloResult {
  std::optional<protocol::Welcome> welcome;
  std::optional<protocol::Reject> reject;
};

class RawClient {
public:
  RawClient(uint16_t port, const protocol::Quantization& q, const char* udp_ip = "127.0.0.1",
            int tcp_rcvbuf = 0)
      : port_(port), quant_(q), tcp(port, tcp_rcvbuf), udp(udp_ip) {}

  HelloResult hello(protocol::Role role, std::string credentials = {},
                    uint16_t version = protocol::kProtocolVersion) {
    protocol::Hello h;
    h.version = version;
    h.role = role;
    h.name = "raw";
    h.credentials = std::move(credentials);
    tcp.send(h);
    HelloResult r;
    for (auto m = tcp.next(5000ms); m; m = tcp.next(5000ms)) {
      if (auto* w = std::get_if<protocol::Welcome>(&*m)) {
        r.welcome = *w;
        welcome = *w;
        return r;
      }
      if (auto* j = std::get_if<protocol::Reject>(&*m)) {
        r.reject = *j;
        return r;
      }
      tcp.seen().push_back(std::move(*m));
    }
    return r;
  }

  [[nodiscard]] uint32_t session() const { return welcome ? welcome->session_id : 0; }
  [[nodiscard]] const protocol::SessionKey& key() const { return welcome->session_key; }

  std::vector<uint8_t> connect_request() {
    return protocol::write_connect_request(key(), session(), next_packet++, welcome->token);
  }
  std::vector<uint8_t> client_update(const protocol::ClientUpdate& u) {
    return protocol::write_client_update(key(), session(), next_packet++, u);
  }
  void send(std::span<const uint8_t> datagram) { udp.send_to(port_, datagram); }

  // ConnectRequest → Challenge → ChallengeResponse; true when the Challenge came and was
  // answered (the server streams from then on).
  bool handshake(Ms timeout = 5000ms) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      send(connect_request());
      const auto until_retry = Clock::now() + 200ms;
      while (Clock::now() < until_retry) {
        auto d = udp.recv(50ms);
        if (!d) continue;
        auto cookie = protocol::read_challenge(key(), *d);
        if (!cookie) continue;
        send(protocol::write_challenge_response(key(), session(), next_packet++, *cookie));
        return true;
      }
    }
    return false;
  }

  // Handles one datagram if one comes within `timeout`: snapshot parts are decoded against
  // the baselines held, complete snapshots acknowledged at once. True if a snapshot completed.
  bool pump(Ms timeout) {
    auto d = udp.recv(timeout);
    if (!d) return false;
    return on_datagram(*d);
  }
  bool udp_pending() { return poll_in(udp.fd(), 0ms) > 0; }

  bool on_datagram(std::span<const uint8_t> d) {
    auto pkt = protocol::read_snapshot_packet(d, key(), welcome->encrypted);
    if (!pkt) {
      if (auto h = protocol::read_header(d); h && h->type == protocol::PacketType::Disconnect) {
        disconnected = true;
      } else {
        ++bad_datagrams;
      }
      return false;
    }
    const auto& h = pkt->header;
    const protocol::View* base = nullptr;
    if (h.baseline_seq != protocol::kNoBaselineSeq) {
      base = find_view(h.baseline_seq);
      if (!base) {
        ++decode_failures;  // the server used a baseline we never completed
        return false;
      }
    }
    auto part = protocol::decode_part(quant_, base, pkt->part);
    if (!part) {
      ++decode_failures;
      return false;
    }
    ++parts;
    auto& p = pending_[h.seq];
    const uint8_t count = part->header.count;
    for (const auto& have : p) {
      if (have.header.index == part->header.index) return false;  // duplicate
    }
    p.push_back(std::move(*part));
    if (p.size() < count) return false;
    auto view = protocol::assemble(std::move(p));
    pending_.erase(h.seq);
    if (!view) {
      ++decode_failures;
      return false;
    }
    if (h.baseline_seq == protocol::kNoBaselineSeq) ++full_snapshots;
    views_.emplace_back(h.seq, std::make_shared<protocol::View>(std::move(*view)));
    while (views_.size() > 64) views_.pop_front();
    latest = views_.back().second;
    acks.received(h.seq);
    ++snapshots;
    if (ack_automatically) send_ack();
    if (pending_.size() > 64) pending_.clear();  // parts of snapshots that never completed
    return true;
  }

  void send_ack() {
    protocol::ClientUpdate u;
    u.has_ack = acks.any();
    u.ack = acks.ack();
    u.ack_bits = acks.bits();
    send(client_update(u));
  }

  std::optional<protocol::Welcome> welcome;
  uint64_t next_packet = 1;
  uint64_t snapshots = 0, full_snapshots = 0, parts = 0, decode_failures = 0, bad_datagrams = 0;
  bool disconnected = false;
  bool ack_automatically = true;
  protocol::AckState acks;
  std::shared_ptr<const protocol::View> latest;

private:
  const protocol::View* find_view(uint16_t seq) const {
    for (const auto& [s, v] : views_) {
      if (s == seq) return v.get();
    }
    return nullptr;
  }

  uint16_t port_;
  protocol::Quantization quant_;
  std::map<uint16_t, std::vector<protocol::DecodedPart>> pending_;
  std::deque<std::pair<uint16_t, std::shared_ptr<const protocol::View>>> views_;

public:
  RawTcp tcp;
  RawUdp udp;
};

// A well-behaved client on a thread of its own: streams, acks, drains its TCP connection,
// and counts complete snapshots (so tests can check it kept receiving during an attack).
class StreamingClient {
public:
  StreamingClient(uint16_t port, const protocol::Quantization& q,
                  protocol::Role role = protocol::Role::Spectator)
      : client_(port, q) {
    ok_ = client_.hello(role).welcome.has_value() && client_.handshake();
    if (ok_) thread_ = std::thread([this] { loop(); });
  }
  ~StreamingClient() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] uint64_t snapshots() const { return snapshots_.load(); }
  [[nodiscard]] uint64_t decode_failures() const { return failures_.load(); }
  [[nodiscard]] uint32_t session() const { return client_.session(); }

  // True once `n` more snapshots have arrived within `timeout`.
  bool receives(uint64_t n, Ms timeout = 5000ms) const {
    const uint64_t target = snapshots() + n;
    const auto until = Clock::now() + timeout;
    while (snapshots() < target && Clock::now() < until) std::this_thread::sleep_for(5ms);
    return snapshots() >= target;
  }

private:
  void loop() {
    while (!stop_) {
      pollfd fds[2] = {{client_.udp.fd(), POLLIN, 0}, {client_.tcp.fd(), POLLIN, 0}};
      ::poll(fds, 2, 10);
      while (client_.pump(0ms) || client_.udp_pending()) {
      }
      // Drain TCP completely every time: never a slow reader.
      for (int i = 0; i < 64 && (fds[1].revents & POLLIN) != 0 && !client_.tcp.eof(); ++i) {
        if (poll_in(client_.tcp.fd(), 0ms) <= 0) break;
        client_.tcp.read_some(0ms);
      }
      while (client_.tcp.next(0ms)) {
      }
      client_.tcp.seen().clear();
      snapshots_ = client_.snapshots;
      failures_ = client_.decode_failures;
      // Keep the session alive when no snapshot needs acking.
      if (Clock::now() - last_keepalive_ > 500ms) {
        client_.send_ack();
        last_keepalive_ = Clock::now();
      }
    }
  }

  RawClient client_;
  bool ok_ = false;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> snapshots_{0}, failures_{0};
  Clock::time_point last_keepalive_ = Clock::now();
  std::thread thread_;
};

// ---- Fixture pieces --------------------------------------------------------------------------

inline protocol::Quantization test_quantization() {
  protocol::Quantization q;
  q.min_x = 0;
  q.min_y = 0;
  q.max_x = 100;
  q.max_y = 100;
  q.tick_rate = 60;
  return q;
}

inline protocol::SceneInfo test_scene() {
  protocol::SceneInfo s;
  s.name = "net test";
  s.max_x = 100;
  s.max_y = 100;
  return s;
}

// `n` agents walking in circles: every one moves every tick, like a crowd.
inline protocol::ViewPtr moving_crowd(const protocol::Quantization& q, uint32_t tick, size_t n,
                                      uint32_t first_id = 1) {
  auto v = std::make_shared<protocol::View>();
  v->tick = tick;
  const float t = static_cast<float>(tick) / static_cast<float>(q.tick_rate);
  for (size_t i = 0; i < n; ++i) {
    const float phase = static_cast<float>(i) * 0.37f;
    const float cx = 10.0f + static_cast<float>(i % 40) * 2.0f;
    const float cy = 10.0f + static_cast<float>(i / 40 % 40) * 2.0f;
    const float w = 0.5f;  // rad/s; radius 1.5 m: 0.75 m/s
    const float x = cx + 1.5f * std::cos(w * t + phase), y = cy + 1.5f * std::sin(w * t + phase);
    const float vx = -1.5f * w * std::sin(w * t + phase), vy = 1.5f * w * std::cos(w * t + phase);
    v->agents.push_back(q.quantize(first_id + static_cast<uint32_t>(i), x, y, vx, vy,
                                   std::numeric_limits<float>::quiet_NaN(),
                                   protocol::WireKind::Virtual, 0, 0));
  }
  return v;
}

inline uint64_t now_us() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

// Publishes a moving crowd at the tick rate from a thread of its own (the simulation thread's
// part), and remembers the recent views by tick.
class Publisher {
public:
  Publisher(net::Server& server, const protocol::Quantization& q, size_t agents)
      : server_(server), quant_(q), agents_(agents), thread_([this] { loop(); }) {}
  ~Publisher() {
    stop_ = true;
    thread_.join();
  }
  protocol::ViewPtr view_at(uint32_t tick) {
    const std::lock_guard lock(mutex_);
    const auto it = views_.find(tick);
    return it == views_.end() ? nullptr : it->second;
  }

private:
  void loop() {
    auto next = Clock::now();
    for (uint32_t tick = 1; !stop_; ++tick) {
      auto v = moving_crowd(quant_, tick, agents_);
      {
        const std::lock_guard lock(mutex_);
        views_[tick] = v;
        if (views_.size() > 600) views_.erase(views_.begin());
      }
      server_.publish(net::Frame{tick, now_us(), v});
      server_.record_tick(0.5, false);
      next += std::chrono::microseconds(1'000'000 / quant_.tick_rate);
      std::this_thread::sleep_until(next);
    }
  }
  net::Server& server_;
  protocol::Quantization quant_;
  size_t agents_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::map<uint32_t, protocol::ViewPtr> views_;
  std::thread thread_;
};

// What a decoder must reproduce exactly: ids, positions, kind, team, flags. Velocities and
// headings of delta-coded agents are derived by encoder and decoder alike (SPEC.md §5.4), so
// they follow the truth within a filter's lag, not exactly. Returns "" when `decoded` matches
// `truth` that way (velocities within `max_velocity_error` m/s), else what differs.
inline std::string compare_views(const protocol::View& decoded, const protocol::View& truth,
                                 float max_velocity_error) {
  if (decoded.agents.size() != truth.agents.size()) {
    return std::to_string(decoded.agents.size()) + " agents, not " +
           std::to_string(truth.agents.size());
  }
  for (size_t i = 0; i < truth.agents.size(); ++i) {
    const auto& a = decoded.agents[i];
    const auto& b = truth.agents[i];
    if (a.id != b.id || a.x != b.x || a.y != b.y || a.kind != b.kind || a.team != b.team ||
        a.flags != b.flags) {
      return "agent " + std::to_string(b.id) + " differs (id, position, kind, team or flags)";
    }
    const float dv =
        std::hypot(protocol::Quantization::vx_of(a) - protocol::Quantization::vx_of(b),
                   protocol::Quantization::vy_of(a) - protocol::Quantization::vy_of(b));
    if (dv > max_velocity_error) {
      return "agent " + std::to_string(b.id) + " velocity off by " + std::to_string(dv) + " m/s";
    }
  }
  return {};
}

inline uint64_t drops(const net::Counters& c, protocol::Drop d) {
  return c.drops[static_cast<size_t>(d)];
}

// Waits until the server has counted a drop of `reason` beyond `before`.
inline bool wait_drop(const net::Server& s, protocol::Drop reason, uint64_t before,
                      Ms timeout = 3000ms) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    if (drops(s.counters(), reason) > before) return true;
    std::this_thread::sleep_for(2ms);
  }
  return false;
}

}  // namespace throng::test
