// Incoming UDP: a receive loop draining the socket with recvmmsg(2), and the checks every
// datagram passes (SPEC.md §4.7), in this order, each failure counted under its
// protocol::Drop reason:
//   size ≤ 1200 → header → ConnectRequest: token (signature, expiry, address, session id)
//   → MAC under the key the token derives → session known → replay window;
//   others: session known (and far enough in the handshake) → MAC under its key → (updates:
//   from the proven endpoint) → replay window → body → permissions.
// Nothing is ever sent to an address before it has proven it receives there, except the
// Challenge, which is smaller than the ConnectRequest that asked for it (no amplification),
// and at most one per session per 100 ms.

#include <sys/socket.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "address.hpp"
#include "server_impl.hpp"
#include "throng/protocol/version.hpp"

namespace throng::net {

namespace asio = boost::asio;
using detail::Clock;
using protocol::Drop;
using udp = asio::ip::udp;

namespace {

constexpr size_t kRecvBatch = 64;
constexpr size_t kRecvBufferBytes = 2048;  // > 1200: a larger datagram shows as MSG_TRUNC
constexpr size_t kMaxRecvPerWake = 4096;   // then let timers and TCP run
constexpr auto kChallengeInterval = std::chrono::milliseconds(100);
// Far beyond any scene (655 m) yet small enough that metres → centimetres stays exact-ish.
constexpr float kViewportLimit = 100000.0f;

bool sane(const protocol::Viewport& v) {
  for (const float f : {v.min_x, v.min_y, v.max_x, v.max_y}) {
    if (!std::isfinite(f) || std::fabs(f) > kViewportLimit) return false;
  }
  return v.min_x <= v.max_x && v.min_y <= v.max_y;
}

}  // namespace

void Server::Impl::receive() {
  recv_storage.resize(kRecvBatch * kRecvBufferBytes);
  udp.async_wait(udp::socket::wait_read, [this](boost::system::error_code ec) {
    if (ec || stopping) return;
    std::array<mmsghdr, kRecvBatch> msgs{};
    std::array<iovec, kRecvBatch> iov{};
    std::array<sockaddr_storage, kRecvBatch> from{};
    size_t total = 0;
    while (total < kMaxRecvPerWake) {
      for (size_t i = 0; i < kRecvBatch; ++i) {
        iov[i] = {recv_storage.data() + i * kRecvBufferBytes, kRecvBufferBytes};
        msgs[i] = {};
        msgs[i].msg_hdr.msg_name = &from[i];
        msgs[i].msg_hdr.msg_namelen = sizeof(sockaddr_storage);
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
      }
      const int n = ::recvmmsg(udp.native_handle(), msgs.data(), kRecvBatch, MSG_DONTWAIT, nullptr);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // EAGAIN: drained
      for (int i = 0; i < n; ++i) {
        udp::endpoint ep;
        const auto len = std::min<size_t>(msgs[i].msg_hdr.msg_namelen, ep.capacity());
        std::memcpy(ep.data(), &from[i], len);
        ep.resize(len);
        const size_t size = std::min<size_t>(msgs[i].msg_len, kRecvBufferBytes);
        on_datagram(std::span<const uint8_t>(recv_storage.data() + i * kRecvBufferBytes, size), ep,
                    (msgs[i].msg_hdr.msg_flags & MSG_TRUNC) != 0);
      }
      total += static_cast<size_t>(n);
      if (static_cast<size_t>(n) < kRecvBatch) break;
    }
    receive();
  });
}

void Server::Impl::on_datagram(std::span<const uint8_t> data, const udp::endpoint& from,
                               bool truncated) {
  detail::AtomicCounters::add(counters.datagrams_in);
  detail::AtomicCounters::add(counters.bytes_in, data.size());
  if (truncated || data.size() > protocol::kMaxDatagramBytes) return drop(Drop::Oversized);
  const auto h = protocol::read_header(data);
  if (!h) return drop(h.error());
  using protocol::PacketType;
  if (h->type != PacketType::ConnectRequest && h->type != PacketType::ChallengeResponse &&
      h->type != PacketType::ClientUpdate && h->type != PacketType::Disconnect) {
    return drop(Drop::BadType);  // server → client types
  }
  if (h->type == PacketType::ConnectRequest) return on_connect_request(data, *h, from);
  const auto it = sessions.find(h->session_id);
  if (it == sessions.end()) return drop(Drop::UnknownSession);
  detail::Session& s = *it->second;
  // A WebSocket session's snapshots and acks are on its connection (SPEC.md §11).
  if (s.transport == detail::Transport::WebSocket) return drop(Drop::NotAllowed);
  if (!protocol::verify_mac(s.key, data)) return drop(Drop::BadMac);
  if (h->type == PacketType::ChallengeResponse) {
    if (s.state == detail::UdpState::AwaitingConnect) return drop(Drop::UnknownSession);
  } else {  // ClientUpdate, Disconnect: only from the proven address of a streaming session
    if (s.state != detail::UdpState::Streaming) return drop(Drop::UnknownSession);
    // Before the replay window, so a copy sent from elsewhere cannot use up its number.
    if (from != s.endpoint) return drop(Drop::WrongAddress);
  }
  if (!s.replay.accept(h->packet)) return drop(Drop::Replayed);
  switch (h->type) {
    case PacketType::ChallengeResponse:
      return on_challenge_response(s, data, from);
    case PacketType::ClientUpdate:
      return on_client_update(s, data);
    default:  // Disconnect: the client is leaving
      end_session(s, protocol::ByeReason::Normal, "client disconnected");
      return;
  }
}

// SPEC.md §4.7: the token first (it carries everything needed to check the rest: the
// address, the expiry, the key the MAC is under), then the MAC, then the session.
void Server::Impl::on_connect_request(std::span<const uint8_t> data,
                                      const protocol::PacketHeader& h, const udp::endpoint& from) {
  const auto token = protocol::read_connect_request(data);
  if (!token) return drop(token.error());
  const auto contents =
      tokens->verify(*token, detail::token_ip(from.address()), detail::unix_ms_now());
  if (!contents) return drop(contents.error());
  if (contents->session_id != h.session_id) return drop(Drop::BadToken);
  if (!protocol::verify_mac(tokens->session_key(*token), data)) return drop(Drop::BadMac);
  const auto it = sessions.find(h.session_id);
  if (it == sessions.end()) return drop(Drop::UnknownSession);  // its TCP connection ended
  detail::Session& s = *it->second;
  // A vision process never streams: its token opens no UDP session (and so no snapshots).
  // Nor does a WebSocket's: its stream is the connection it came in on.
  if (s.role == protocol::Role::Vision || s.transport == detail::Transport::WebSocket) {
    return drop(Drop::NotAllowed);
  }
  if (!s.replay.accept(h.packet)) return drop(Drop::Replayed);
  const auto now = Clock::now();
  s.last_udp = now;
  if (s.state == detail::UdpState::Streaming && from == s.endpoint) return;  // proven already
  if (s.state != detail::UdpState::Streaming) s.state = detail::UdpState::Challenged;
  if (!s.challenged_once) protocol::random_bytes(s.cookie);
  if (s.challenged_once && now - s.last_challenge < kChallengeInterval) {
    return;  // answered recently: retransmissions (or a flood) earn no more datagrams
  }
  s.pending_endpoint = from;
  s.challenged_once = true;
  s.last_challenge = now;
  const auto challenge = protocol::write_challenge(s.key, s.id, s.next_packet++, s.cookie);
  detail::send_now(udp.native_handle(), from, challenge, counters);
}

void Server::Impl::on_challenge_response(detail::Session& s, std::span<const uint8_t> data,
                                         const udp::endpoint& from) {
  const auto cookie = protocol::read_challenge_response(data);
  if (!cookie) return drop(cookie.error());
  if (s.state == detail::UdpState::Streaming && from == s.endpoint) {
    s.last_udp = Clock::now();  // a duplicate of the response that started the stream
    return;
  }
  if (!s.challenged_once) return drop(Drop::BadValue);
  if (from != s.pending_endpoint) return drop(Drop::WrongAddress);
  if (!protocol::mac_equal(*cookie, s.cookie)) return drop(Drop::BadValue);  // constant time
  const auto now = Clock::now();
  if (s.state != detail::UdpState::Streaming) {
    s.state = detail::UdpState::Streaming;
    counters.streaming.fetch_add(1);
    // Starts full: half a second of budget, enough for a first full snapshot of a large
    // crowd without waiting.
    const double rate = config.budget_bps;
    s.bucket = detail::TokenBucket(rate, rate * detail::kBucketSeconds, now);
  }
  s.endpoint = from;
  s.last_udp = now;
}

void Server::Impl::on_client_update(detail::Session& s, std::span<const uint8_t> data) {
  const auto u = protocol::read_client_update(data);
  if (!u) return drop(u.error());
  const auto now = Clock::now();
  s.last_udp = now;
  if (u->has_ack) {
    for (auto& e : s.ring) {
      if (e.acked || !protocol::acked_by(e.seq, u->ack, u->ack_bits)) continue;
      e.acked = true;
      if (e.seq == u->ack) {
        s.rtt.sample(std::chrono::duration<double, std::milli>(now - e.sent).count());
      }
    }
  }
  if (u->input) {
    if (s.role != protocol::Role::Player) {
      drop(Drop::NotAllowed);  // spectators and operators watch; only players steer
    } else {
      // Newest input wins until the simulation takes it: at most one per session per tick.
      const std::lock_guard lock(command_mutex);
      pending_inputs[s.id] = *u->input;
    }
  }
  if (u->viewport) {
    if (sane(*u->viewport)) {
      s.viewport = *u->viewport;
    } else {
      drop(Drop::BadValue);
    }
  }
}

}  // namespace throng::net
