// Connection lifecycle: connect, give up, back off, reconnect, stop.

#include <algorithm>
#include <chrono>
#include <random>
#include <string>
#include <utility>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "backoff.hpp"
#include "session_impl.hpp"

namespace throng::client {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {

uint64_t seed_of(const ClientConfig& config) {
  if (config.seed != 0) return config.seed;
  std::random_device rd;
  return (uint64_t{rd()} << 32) ^ rd();
}

}  // namespace

Session::Impl::Impl(asio::io_context& io_context, ClientConfig cfg)
    : io(io_context), config(std::move(cfg)), backoff_timer(io_context), rng(seed_of(config)) {}

void Session::Impl::set_state(ConnectionState s) {
  std::lock_guard lock(mu);
  if (state != ConnectionState::Stopped) state = s;
}

void Session::Impl::set_state(ConnectionState s, std::string why) {
  std::lock_guard lock(mu);
  if (state != ConnectionState::Stopped) state = s;
  reason = std::move(why);
}

void Session::Impl::start_io() {
  if (stopped || stop_requested) return;
  connect();
}

void Session::Impl::connect() {
  if (stopped || stop_requested) return;
  auto c = std::make_shared<Connection>(io);
  conn = c;
  c->started = Clock::now();
  set_state(ConnectionState::Connecting);
  arm_timer(c);
  c->resolver.async_resolve(
      config.host, std::to_string(config.port),
      [self = shared_from_this(), c](const boost::system::error_code& ec,
                                     const tcp::resolver::results_type& results) {
        if (!self->current(c)) return;
        if (ec) {
          self->lost(c, "cannot resolve " + self->config.host + ": " + ec.message());
          return;
        }
        asio::async_connect(c->tcp, results,
                            [self, c](const boost::system::error_code& e, const tcp::endpoint&) {
                              if (!self->current(c)) return;
                              if (e) {
                                self->lost(c, "cannot connect: " + e.message());
                                return;
                              }
                              self->on_connected(c);
                            });
      });
}

void Session::Impl::on_connected(const std::shared_ptr<Connection>& c) {
  c->tcp_connected = true;
  boost::system::error_code ec;
  c->tcp.set_option(tcp::no_delay(true), ec);  // small control frames: no Nagle delay
  protocol::Hello hello;
  hello.role = config.role;
  hello.name = config.name.substr(0, protocol::kMaxNameBytes);
  hello.credentials = config.credentials.substr(0, protocol::kMaxCredentialBytes);
  send_frame(c, hello);
  read_tcp(c);
}

void Session::Impl::teardown(const std::shared_ptr<Connection>& c) {
  if (!c || c->closed) return;
  c->closed = true;
  boost::system::error_code ec;
  c->resolver.cancel();
  c->timer.cancel();
  c->tcp.close(ec);
  c->udp.close(ec);
  if (conn == c) {
    conn.reset();
    publish();  // its incomplete snapshots are missed now
  }
}

void Session::Impl::lost(const std::shared_ptr<Connection>& c, std::string why) {
  teardown(c);
  if (stopped) return;
  if (config.reconnect) {
    schedule_reconnect(std::move(why));
  } else {
    set_state(ConnectionState::Stopped, std::move(why));
    stopped = true;
  }
}

void Session::Impl::rejected(const std::shared_ptr<Connection>& c, const protocol::Reject& reject) {
  teardown(c);
  if (stopped) return;
  // A full or closing server may have room later; any other refusal will not change.
  const bool transient = reject.code == protocol::RejectCode::ServerFull ||
                         reject.code == protocol::RejectCode::ShuttingDown;
  if (transient && config.reconnect) {
    schedule_reconnect("rejected: " + reject.reason);
    return;
  }
  set_state(ConnectionState::Rejected, reject.reason);
  stopped = true;
}

void Session::Impl::schedule_reconnect(std::string why) {
  set_state(ConnectionState::Backoff, std::move(why));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double delay =
      detail::backoff_delay_s(config.reconnect_min_s, config.reconnect_max_s, failures, unit(rng));
  ++failures;
  backoff_timer.expires_after(
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(delay)));
  backoff_timer.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (ec || self->stopped || self->conn) return;
    ++self->io_stats.reconnects;
    self->publish();
    self->connect();
  });
}

void Session::Impl::stop_io() {
  if (stopped && !conn) {
    backoff_timer.cancel();
    return;
  }
  stopped = true;
  backoff_timer.cancel();
  if (auto c = conn) {
    // Best effort goodbye on both channels; the sockets close right after, so nothing waits.
    boost::system::error_code ec;
    if (c->welcomed) {
      const auto bye = protocol::write_client_disconnect(c->welcome.session_key,
                                                         c->welcome.session_id, c->next_packet++);
      c->udp.send(asio::buffer(bye), 0, ec);
    }
    if (c->tcp.is_open() && !c->writing) {
      const auto frame = protocol::encode_frame(protocol::Bye{protocol::ByeReason::Normal, "bye"});
      c->tcp.non_blocking(true, ec);
      if (!ec) c->tcp.write_some(asio::buffer(frame), ec);
    }
    teardown(c);
  }
  set_state(ConnectionState::Stopped);
}

// Says where a connection that gave up was stuck (load tests report these).
std::string Session::Impl::silence_reason(const Connection& c) {
  switch (c.phase) {
    case detail::UdpPhase::Streaming:
      return "no snapshot for 3 s";
    case detail::UdpPhase::Requesting:
      return "no Challenge within 10 s of connecting";
    case detail::UdpPhase::Responding:
      return "no snapshot after the handshake within 10 s of connecting";
    case detail::UdpPhase::None:
      break;
  }
  return c.tcp_connected ? "no Welcome within 10 s of connecting"
                         : "TCP connect did not complete within 10 s";
}

// Streaming: 3 s without a snapshot. Before that: the handshake timeout from the start.
Session::Impl::Clock::time_point Session::Impl::give_up_at(const Connection& c) {
  return c.phase == detail::UdpPhase::Streaming ? c.last_snapshot + detail::kSilenceTimeout
                                                : c.started + detail::kHandshakeTimeout;
}

void Session::Impl::arm_timer(const std::shared_ptr<Connection>& c) {
  if (c->closed) return;
  // Wake for the earliest of: giving up, a handshake resend, a keepalive.
  Clock::time_point next = give_up_at(*c);
  if (c->phase == detail::UdpPhase::Requesting || c->phase == detail::UdpPhase::Responding)
    next = std::min(next, c->last_handshake + detail::kHandshakeResend);
  if (c->phase == detail::UdpPhase::Streaming)
    next = std::min(next, c->last_update + detail::kKeepalive);
  c->timer.expires_at(next);
  c->timer.async_wait([self = shared_from_this(), c](const boost::system::error_code& ec) {
    if (ec || !self->current(c)) return;
    self->on_timer(c);
  });
}

void Session::Impl::on_timer(const std::shared_ptr<Connection>& c) {
  const auto now = Clock::now();
  if (now >= give_up_at(*c)) {
    lost(c, silence_reason(*c));
    return;
  }
  switch (c->phase) {
    case detail::UdpPhase::Requesting:
      if (now - c->last_handshake >= detail::kHandshakeResend) send_connect_request(c);
      break;
    case detail::UdpPhase::Responding:
      if (now - c->last_handshake >= detail::kHandshakeResend) send_challenge_response(c);
      break;
    case detail::UdpPhase::Streaming:
      if (now - c->last_update >= detail::kKeepalive) send_update(c);
      break;
    case detail::UdpPhase::None:
      break;
  }
  arm_timer(c);
}

void Session::Impl::publish() {
  const auto* r = conn && conn->receiver ? &*conn->receiver : nullptr;
  const uint64_t pending = r != nullptr ? r->pending() : 0;
  std::lock_guard lock(mu);
  auto& s = stats;
  s.datagrams = io_stats.datagrams;
  s.bytes = io_stats.bytes;
  s.reconnects = io_stats.reconnects;
  s.connects = io_stats.connects;
  s.rtt_ms = rtt.any() ? rtt.srtt_ms() : 0.0;
  s.parts = counters.parts;
  s.snapshots = counters.snapshots;
  s.snapshots_expected = counters.expected;
  const uint64_t done = counters.snapshots + pending;
  s.snapshots_missed = counters.expected > done ? counters.expected - done : 0;
  s.decoded_agents = counters.decoded_agents;
  s.full_snapshots = counters.full_snapshots;
  s.duplicates = counters.duplicates;
  s.late_parts = counters.late_parts;
  s.decode_errors = counters.decode_errors;
  s.verify_failures = counters.verify_failures;
  s.snapshot_bytes = counters.snapshot_bytes;
  s.snapshot_agents = counters.snapshot_agents;
  for (size_t i = 0; i < s.drops.size(); ++i) s.drops[i] = counters.drops[i] + io_stats.drops[i];
  const size_t room =
      s.age_ms.size() < detail::kMaxAgeSamples ? detail::kMaxAgeSamples - s.age_ms.size() : 0;
  s.age_ms.insert(s.age_ms.end(), new_ages.begin(),
                  new_ages.begin() + static_cast<std::ptrdiff_t>(std::min(room, new_ages.size())));
  new_ages.clear();
}

}  // namespace throng::client
