// The UDP side: ConnectRequest (resent until a Challenge), ChallengeResponse (resent until
// the first snapshot), then snapshot parts in and ClientUpdates (acks, input, viewport) out.
// The socket is drained without blocking each time it becomes readable, a bounded number of
// datagrams at a time so one busy session cannot starve the others on the same thread.

#include <chrono>
#include <span>
#include <vector>

#include <boost/asio/post.hpp>

#include "session_impl.hpp"

namespace throng::client {

namespace asio = boost::asio;

namespace {

uint64_t unix_now_us() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

void count(ClientStats& s, protocol::Drop d) {
  ++s.drops[static_cast<size_t>(d)];
}

}  // namespace

void Session::Impl::wait_udp(const std::shared_ptr<Connection>& c) {
  c->udp.async_wait(asio::ip::udp::socket::wait_read,
                    [self = shared_from_this(), c](const boost::system::error_code& ec) {
                      if (ec || !self->current(c)) return;
                      self->on_udp_readable(c);
                    });
}

void Session::Impl::on_udp_readable(const std::shared_ptr<Connection>& c) {
  int n = 0;
  for (; n < detail::kMaxDatagramsPerWake && current(c); ++n) {
    boost::system::error_code ec;
    const size_t len = c->udp.receive(asio::buffer(c->udp_buf), 0, ec);
    if (ec == asio::error::would_block || ec == asio::error::try_again) break;
    // A connected UDP socket reports an ICMP "port unreachable" from an earlier send as an
    // error on a later receive; the server may be restarting. The silence timeout decides.
    if (ec == asio::error::connection_refused) continue;
    if (ec) break;
    ++io_stats.datagrams;
    io_stats.bytes += len;
    on_datagram(c, std::span<const uint8_t>(c->udp_buf.data(), len));
  }
  publish();
  if (!current(c)) return;
  if (n == detail::kMaxDatagramsPerWake) {
    // More may be waiting: let the other sessions run first, then drain again.
    asio::post(io, [self = shared_from_this(), c] {
      if (self->current(c)) self->on_udp_readable(c);
    });
    return;
  }
  wait_udp(c);
}

void Session::Impl::on_datagram(const std::shared_ptr<Connection>& c, std::span<const uint8_t> d) {
  if (d.size() > protocol::kMaxDatagramBytes) {
    count(io_stats, protocol::Drop::Oversized);
    return;
  }
  const auto header = protocol::read_header(d);
  if (!header) {
    count(io_stats, header.error());
    return;
  }
  if (header->session_id != c->welcome.session_id) {
    count(io_stats, protocol::Drop::UnknownSession);
    return;
  }
  const auto& key = c->welcome.session_key;
  switch (header->type) {
    case protocol::PacketType::Challenge: {
      const auto cookie = protocol::read_challenge(key, d);
      if (!cookie) {
        count(io_stats, cookie.error());
        return;
      }
      if (c->phase != detail::UdpPhase::Requesting) return;  // a resend's answer: done already
      c->cookie = *cookie;
      c->phase = detail::UdpPhase::Responding;
      send_challenge_response(c);
      arm_timer(c);
      return;
    }
    case protocol::PacketType::Snapshot:
      on_snapshot(c, d);
      return;
    case protocol::PacketType::Disconnect:
      if (!protocol::verify_mac(key, d)) {
        count(io_stats, protocol::Drop::BadMac);
        return;
      }
      lost(c, "the server ended the session");
      return;
    default:
      count(io_stats, protocol::Drop::BadType);
      return;
  }
}

void Session::Impl::on_snapshot(const std::shared_ptr<Connection>& c, std::span<const uint8_t> d) {
  if (c->phase == detail::UdpPhase::Requesting || c->phase == detail::UdpPhase::None) {
    // The server streams only after our ChallengeResponse; this one is not for this attempt.
    count(io_stats, protocol::Drop::UnknownSession);
    return;
  }
  const auto packet =
      protocol::read_snapshot_packet(d, c->welcome.session_key, c->welcome.encrypted);
  if (!packet) {
    count(io_stats, packet.error());
    return;
  }
  const auto now = Clock::now();
  if (c->phase != detail::UdpPhase::Streaming) {
    c->phase = detail::UdpPhase::Streaming;
    c->last_update = now;
    failures = 0;
    ++io_stats.connects;
    set_state(ConnectionState::Streaming, {});
  }
  c->last_snapshot = now;

  // RTT: the server echoes the newest of our packets it accepted. It answers only when it next
  // sends a snapshot, so this includes up to one snapshot interval of waiting.
  const uint64_t acked = packet->header.ack_packet;
  if (acked > c->last_ack_packet) {
    c->last_ack_packet = acked;
    const auto& sent = c->sent[acked % c->sent.size()];
    if (sent.first == acked)
      rtt.sample(std::chrono::duration<double, std::milli>(now - sent.second).count());
  }

  c->arrival_s = std::chrono::duration<double>(now.time_since_epoch()).count();
  const auto done = c->receiver->on_part(packet->header, packet->part, d.size(), c->sink);
  if (!done) return;
  const double age_ms =
      (static_cast<double>(unix_now_us()) - static_cast<double>(done->tick_time_us)) / 1000.0;
  new_ages.push_back(static_cast<float>(age_ms));
  if (done->view) {
    std::lock_guard lock(mu);
    latest = done->view;
  }
  send_update(c);  // ack a complete snapshot at once: the server's next delta depends on it
}

void Session::Impl::send_datagram(const std::shared_ptr<Connection>& c, uint64_t packet,
                                  const std::vector<uint8_t>& d) {
  boost::system::error_code ec;
  c->udp.send(asio::buffer(d), 0, ec);  // non-blocking: a full buffer drops it, like the network
  c->sent[packet % c->sent.size()] = {packet, Clock::now()};
}

void Session::Impl::send_connect_request(const std::shared_ptr<Connection>& c) {
  const uint64_t n = c->next_packet++;
  send_datagram(c, n,
                protocol::write_connect_request(c->welcome.session_key, c->welcome.session_id, n,
                                                c->welcome.token));
  c->last_handshake = Clock::now();
}

void Session::Impl::send_challenge_response(const std::shared_ptr<Connection>& c) {
  const uint64_t n = c->next_packet++;
  send_datagram(c, n,
                protocol::write_challenge_response(c->welcome.session_key, c->welcome.session_id, n,
                                                   c->cookie));
  c->last_handshake = Clock::now();
}

void Session::Impl::send_update(const std::shared_ptr<Connection>& c) {
  protocol::ClientUpdate u;
  const auto& acks = c->receiver->acks();
  u.has_ack = acks.any();
  u.ack = acks.ack();
  u.ack_bits = acks.bits();
  {
    std::lock_guard lock(mu);
    if (config.role == protocol::Role::Player) u.input = input;
    u.viewport = viewport;
  }
  const uint64_t n = c->next_packet++;
  send_datagram(c, n,
                protocol::write_client_update(c->welcome.session_key, c->welcome.session_id, n, u));
  c->last_update = Clock::now();
}

}  // namespace throng::client
