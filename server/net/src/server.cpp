// Server: start-up (binding TCP and UDP on one port), the network thread, accepting, the
// housekeeping timer (timeouts, stats) and shutdown; and the thread-safe entry points the
// simulation thread calls. See server.hpp for the threading model.

#include "throng/net/server.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <string>

#include <boost/asio/post.hpp>
#include <boost/asio/socket_base.hpp>

#include "server_impl.hpp"
#include "throng/net/websocket.hpp"
#include "ws_connection.hpp"
#include "ws_origin.hpp"

namespace throng::net {

namespace asio = boost::asio;
using detail::Clock;
using tcp = asio::ip::tcp;
using udp = asio::ip::udp;

namespace {

constexpr auto kHousekeepingPeriod = std::chrono::milliseconds(100);
constexpr auto kShutdownFlush = std::chrono::milliseconds(500);  // Bye frames' last chance
constexpr double kLingerLimitS = 2.0;  // a closing connection waits this long for the peer
// Connections that have not said Hello yet, beyond max_clients: enough for a burst of
// legitimate connects, few enough that silent sockets cannot pile up.
constexpr size_t kSpareConnections = 64;
// WebSockets that have not said Hello yet: a page opens one and says Hello at once, so a few
// are plenty; their own allowance, so that a page opening sockets it never uses cannot take
// TCP's (players, the operator, vision), nor hold one long (ws_hello_timeout_s).
constexpr size_t kSpareWebSockets = 16;
// Kernel socket buffers: a snapshot tick to a thousand clients is several megabytes at once.
constexpr int kUdpBufferBytes = 8 * 1024 * 1024;

sim::Status net_error(const std::string& what) {
  return sim::Status::error(sim::ErrorCode::InvalidArgument, what);
}

sim::Status check_config(const ServerConfig& c, const protocol::Quantization& q) {
  if (!q.valid()) return net_error("invalid quantization (scene bounds or tick rate)");
  if (c.snapshot_rate == 0 || q.tick_rate % c.snapshot_rate != 0) {
    return net_error("snapshot rate " + std::to_string(c.snapshot_rate) +
                     " Hz must divide the tick rate " + std::to_string(q.tick_rate) + " Hz");
  }
  if (c.max_clients == 0) return net_error("max_clients must be at least 1");
  if (c.budget_bps < 8000) return net_error("bandwidth budget below 8 kbit/s");
  if (c.baseline_window == 0 || c.baseline_window > 1024) {
    return net_error("baseline window must be 1..1024 snapshots");
  }
  if (c.tcp_queue_bytes < 1024) return net_error("TCP queue below 1 KiB");
  const auto positive = [](double v) { return v > 0 && v < 1e7; };
  if (!positive(c.token_lifetime_s) || !positive(c.udp_timeout_s) ||
      !positive(c.handshake_timeout_s) || !positive(c.stats_interval_s) ||
      !positive(c.ws_hello_timeout_s)) {
    return net_error("timeouts and intervals must be positive numbers of seconds");
  }
  return sim::Status::success();
}

}  // namespace

// ---- Impl: construction, binding, thread -------------------------------------------------

Server::Impl::Impl(const ServerConfig& c, const protocol::SceneInfo& s,
                   const protocol::Quantization& q)
    : config(c),
      scene(s),
      quant(q),
      work(asio::make_work_guard(io)),
      acceptor(io),
      udp(io),
      housekeeping_timer(io),
      shutdown_timer(io),
      cache(q, counters) {
  config.max_ws_clients = std::min(config.max_ws_clients, config.max_clients);
  ticks_per_snapshot = std::max<uint32_t>(1, q.tick_rate / std::max<uint16_t>(1, c.snapshot_rate));
  protocol::crypto_init();
  // A fresh secret per run: tokens from an earlier run (or another server) never verify.
  tokens = std::make_unique<protocol::TokenAuthority>(protocol::random_secret());
  protocol::random_bytes(compare_key);
}

Server::Impl::~Impl() = default;

sim::Status Server::Impl::bind() {
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(config.bind_address, ec);
  if (ec) return net_error("cannot listen: '" + config.bind_address + "' is not an IP address");
  // With port 0 the TCP port is the kernel's choice and UDP must get the same number; another
  // program may hold it for UDP, so try a few times.
  const int attempts = config.port == 0 ? 16 : 1;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    const tcp::endpoint tep(address, config.port);
    const auto where = [&](uint16_t port) {
      return config.bind_address + ":" + std::to_string(port);
    };
    acceptor.open(tep.protocol(), ec);
    if (!ec) acceptor.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) acceptor.bind(tep, ec);
    if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      boost::system::error_code ignored;
      acceptor.close(ignored);
      return net_error("cannot listen on " + where(config.port) + " (tcp): " + ec.message());
    }
    const uint16_t port = acceptor.local_endpoint().port();
    const udp::endpoint uep(address, port);
    udp.open(uep.protocol(), ec);
    if (!ec) udp.bind(uep, ec);
    if (ec) {
      boost::system::error_code ignored;
      udp.close(ignored);
      acceptor.close(ignored);
      if (config.port == 0 && ec == asio::error::address_in_use) continue;
      return net_error("cannot bind " + where(port) + " (udp): " + ec.message());
    }
    bound_port = port;
    break;
  }
  if (bound_port == 0) return net_error("cannot find a port free for both tcp and udp");
  udp.non_blocking(true, ec);
  // Larger kernel buffers absorb a snapshot tick's burst; the kernel caps them at
  // net.core.{w,r}mem_max, which is fine: sends that still do not fit are counted.
  udp.set_option(asio::socket_base::send_buffer_size(kUdpBufferBytes), ec);
  udp.set_option(asio::socket_base::receive_buffer_size(kUdpBufferBytes), ec);
  return sim::Status::success();
}

void Server::Impl::run() {
  next_stats = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(config.stats_interval_s));
  accept();
  receive();
  housekeeping();
  thread = std::thread([this] { io.run(); });
}

void Server::Impl::stop() {
  if (!thread.joinable()) return;
  asio::post(io, [this] { begin_shutdown(); });
  thread.join();
}

// ---- accepting, housekeeping, stats, shutdown ----------------------------------------------

void Server::Impl::accept() {
  accepting = true;
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (stopping) return;
    if (ec) {
      if (ec == asio::error::operation_aborted) return;
      accepting = false;  // e.g. out of file descriptors: housekeeping tries again later
      return;
    }
    if (!room_for_connection()) {
      boost::system::error_code ignored;
      socket.close(ignored);  // beyond any legitimate load: refuse without a word
    } else {
      auto c =
          std::make_shared<detail::TcpConnection>(std::move(socket), *this, config.tcp_queue_bytes);
      connections.insert(c);
      c->start();
    }
    accept();
  });
}

bool Server::Impl::room_for_connection() const {
  return connections.size() - ws_connections < size_t{config.max_clients} + kSpareConnections;
}

// WebSockets have room of their own, apart from TCP's: their sessions (max_ws_clients) and a
// few not yet Hello'd; a refusal is counted, not answered (the socket closes as it goes).
void Server::Impl::on_websocket(tcp::socket socket,
                                boost::beast::http::request<boost::beast::http::empty_body> req) {
  if (stopping) return;
  if (ws_awaiting_hello >= kSpareWebSockets) {
    counters.refuse(WsRefusal::Pending);
    return;
  }
  const auto header = [&](boost::beast::http::field f) {
    const auto it = req.find(f);
    return it == req.end() ? std::string_view()
                           : std::string_view(it->value().data(), it->value().size());
  };
  const bool allowed =
      detail::origin_allowed(header(boost::beast::http::field::origin),
                             header(boost::beast::http::field::host), config.ws_allowed_origins);
  auto c = std::make_shared<detail::WsConnection>(std::move(socket), std::move(req), *this,
                                                  config.tcp_queue_bytes);
  connections.insert(c);
  ++ws_connections;
  ++ws_awaiting_hello;
  if (allowed) {
    c->start();
  } else {
    counters.refuse(WsRefusal::Origin);
    c->refuse(403, "this server's WebSocket is not for pages of that origin\n");
  }
}

void Server::Impl::housekeeping() {
  housekeeping_timer.expires_after(kHousekeepingPeriod);
  housekeeping_timer.async_wait([this](boost::system::error_code ec) {
    if (ec || stopping) return;
    const auto now = Clock::now();
    if (!accepting) accept();
    // Copies: closing a connection erases it (and its session) from the containers.
    const std::vector<std::shared_ptr<detail::Connection>> conns(connections.begin(),
                                                                 connections.end());
    for (const auto& c : conns) {
      if (c->closing()) {
        if (detail::seconds_between(c->closing_since(), now) > kLingerLimitS) c->close();
      } else if (c->session == 0 &&
                 detail::seconds_between(c->opened(), now) >
                     (c->websocket() ? config.ws_hello_timeout_s : config.handshake_timeout_s)) {
        c->send(protocol::Bye{protocol::ByeReason::Timeout, "no Hello received in time"});
        c->close_after_flush();
      }
    }
    std::vector<uint32_t> timed_out_handshake, timed_out_udp;
    for (const auto& [id, s] : sessions) {
      // A vision process only talks TCP: it has no handshake to finish and no UDP to time
      // out; its session lasts as long as its connection.
      if (s->role == protocol::Role::Vision) continue;
      // Nor does a WebSocket: it streams from its Welcome, and lasts as its connection does.
      if (s->transport == detail::Transport::WebSocket) continue;
      if (s->state != detail::UdpState::Streaming) {
        if (detail::seconds_between(s->welcomed, now) > config.handshake_timeout_s) {
          timed_out_handshake.push_back(id);
        }
      } else if (detail::seconds_between(s->last_udp, now) > config.udp_timeout_s) {
        timed_out_udp.push_back(id);
      }
    }
    for (const uint32_t id : timed_out_handshake) {
      if (auto it = sessions.find(id); it != sessions.end()) {
        end_session(*it->second, protocol::ByeReason::Timeout,
                    "UDP handshake not completed within the handshake timeout");
      }
    }
    for (const uint32_t id : timed_out_udp) {
      if (auto it = sessions.find(id); it != sessions.end()) {
        end_session(*it->second, protocol::ByeReason::Timeout,
                    "no valid UDP datagram within the UDP timeout");
      }
    }
    if (now >= next_stats) {
      send_stats();
      next_stats = now + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(config.stats_interval_s));
    }
    housekeeping();
  });
}

void Server::Impl::send_stats() {
  const detail::TickSummary t = tick_stats.take_interval();
  const Counters c = counters.read();
  protocol::ServerStats s;
  s.ticks = t.ticks;
  s.late_ticks = t.late_ticks;
  s.tick_ms_p50 = t.p50_ms;
  s.tick_ms_p99 = t.p99_ms;
  s.clients = c.clients;
  s.datagrams_in = c.datagrams_in;
  s.datagrams_out = c.datagrams_out;
  s.bytes_in = c.bytes_in;
  s.bytes_out = c.bytes_out;
  s.encodes = c.encodes;
  s.encode_cache_hits = c.encode_cache_hits;
  s.drops = c.drops;
  broadcast(detail::make_frame(s));
}

void Server::Impl::broadcast(const detail::FramePtr& frame) {
  std::vector<std::shared_ptr<detail::Connection>> targets;
  targets.reserve(sessions.size());
  for (const auto& [id, s] : sessions) {
    if (auto c = s->connection.lock()) targets.push_back(std::move(c));
  }
  for (const auto& c : targets) c->send(frame);
}

void Server::Impl::begin_shutdown() {
  stopping = true;
  boost::system::error_code ec;
  acceptor.close(ec);
  housekeeping_timer.cancel();
  // Tell streaming clients over UDP too: it reaches them even when TCP is backed up.
  for (const auto& [id, s] : sessions) {
    if (s->state != detail::UdpState::Streaming || s->transport != detail::Transport::Udp) continue;
    const auto bye = protocol::write_server_disconnect(s->key, s->id, s->next_packet++);
    detail::send_now(udp.native_handle(), s->endpoint, bye, counters);
  }
  const auto bye = detail::make_frame(
      protocol::Bye{protocol::ByeReason::ShuttingDown, "the server is shutting down"});
  const std::vector<std::shared_ptr<detail::Connection>> conns(connections.begin(),
                                                               connections.end());
  for (const auto& c : conns) {
    if (c->session != 0) c->send(bye);
    c->close_after_flush();
  }
  if (connections.empty()) {
    io.stop();
    return;
  }
  shutdown_timer.expires_after(kShutdownFlush);
  shutdown_timer.async_wait([this](boost::system::error_code) { io.stop(); });
}

void Server::Impl::end_session(detail::Session& s, protocol::ByeReason reason,
                               const std::string& text) {
  const uint32_t id = s.id;
  if (auto c = s.connection.lock()) {
    c->send(protocol::Bye{reason, text});
    c->close_after_flush();
    c->session = 0;
  }
  remove_session(id);
}

void Server::Impl::remove_session(uint32_t id) {
  const auto it = sessions.find(id);
  if (it == sessions.end()) return;
  const detail::Session& s = *it->second;
  if (s.state == detail::UdpState::Streaming) counters.streaming.fetch_sub(1);
  counters.clients.fetch_sub(1);
  counters.clients_by_role[static_cast<size_t>(s.role)].fetch_sub(1);
  if (s.transport == detail::Transport::WebSocket) counters.ws_clients.fetch_sub(1);
  if (s.role == protocol::Role::Player) push_command(PlayerLeft{id});
  {
    const std::lock_guard lock(command_mutex);
    pending_inputs.erase(id);
  }
  if (!s.cameras.empty()) {
    const std::lock_guard lock(vision_mutex);
    std::erase_if(vision_cameras, [id](const VisionCamera& v) { return v.session == id; });
  }
  sessions.erase(it);
}

// ---- Server --------------------------------------------------------------------------------

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() {
  if (impl_) impl_->stop();
}

sim::Result<std::unique_ptr<Server>> Server::start(const ServerConfig& config,
                                                   const protocol::SceneInfo& scene,
                                                   const protocol::Quantization& quantization) {
  if (sim::Status s = check_config(config, quantization); !s.ok()) return s;
  auto impl = std::make_unique<Impl>(config, scene, quantization);
  if (sim::Status s = impl->bind(); !s.ok()) return s;
  impl->run();
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

uint16_t Server::port() const {
  return impl_->bound_port;
}

void Server::publish(Frame frame) {
  Impl& m = *impl_;
  if (!frame.view || frame.tick % m.ticks_per_snapshot != 0) return;
  bool post = false;
  {
    const std::lock_guard lock(m.frame_mutex);
    // The network thread is behind: the newest frame replaces the one it has not taken yet.
    if (m.frame_slot) detail::AtomicCounters::add(m.counters.frames_coalesced);
    m.frame_slot = std::move(frame);
    post = !m.frame_posted;
    m.frame_posted = true;
  }
  if (post) asio::post(m.io, [&m] { m.on_frame(); });
}

void Server::publish_event(const protocol::Event& event) {
  Impl& m = *impl_;
  asio::post(m.io, [&m, event, frame = detail::make_frame(event)] {
    m.note_standing(event, frame);
    if (!m.stopping) m.broadcast(frame);
  });
}

void Server::Impl::note_standing(const protocol::Event& event, const detail::FramePtr& frame) {
  using protocol::EventKind;
  switch (event.kind) {
    case EventKind::ModeChange:  // a new mode starts with no scores
      standing_mode = frame;
      standing_scores.clear();
      break;
    case EventKind::RoundStarted:  // scores count per round
      standing_scores.clear();
      break;
    case EventKind::Score: {
      // At most 255 teams: a linear search over a handful is cheaper than a map.
      auto it = std::find_if(standing_scores.begin(), standing_scores.end(),
                             [&](const auto& s) { return s.first == event.agent_id; });
      if (it != standing_scores.end()) {
        it->second = frame;
      } else if (event.agent_id >= 1 && event.agent_id <= 255) {
        standing_scores.emplace_back(event.agent_id, frame);
      }
      break;
    }
    default:
      break;
  }
}

void Server::Impl::send_standing(detail::Connection& c) const {
  if (standing_mode) c.send(standing_mode);
  for (const auto& [team, frame] : standing_scores) c.send(frame);
}

void Server::assign_leader(uint32_t session, uint32_t leader_wire_id) {
  Impl& m = *impl_;
  asio::post(m.io, [&m, session, leader_wire_id] {
    const auto it = m.sessions.find(session);
    if (it == m.sessions.end()) return;
    it->second->leader = leader_wire_id;
    if (auto c = it->second->connection.lock()) {
      protocol::Event e;
      e.kind = protocol::EventKind::LeaderAssigned;
      e.tick = m.last_tick;
      e.agent_id = leader_wire_id;
      c->send(e);
    }
  });
}

void Server::send_operator_result(uint32_t session, const protocol::OperatorResult& result) {
  Impl& m = *impl_;
  asio::post(m.io, [&m, session, frame = detail::make_frame(result)] {
    const auto it = m.sessions.find(session);
    if (it == m.sessions.end()) return;
    if (auto c = it->second->connection.lock()) c->send(frame);
  });
}

std::vector<VisionCamera> Server::vision_cameras() const {
  const std::lock_guard lock(impl_->vision_mutex);
  return impl_->vision_cameras;
}

void Server::send_to_vision(uint32_t session, const protocol::OperatorCommand& command) {
  Impl& m = *impl_;
  asio::post(m.io, [&m, session, frame = detail::make_frame(command)] {
    const auto it = m.sessions.find(session);
    if (it == m.sessions.end() || it->second->role != protocol::Role::Vision) return;
    if (auto c = it->second->connection.lock()) c->send(frame);
  });
}

void Server::adopt_websocket(WebSocketUpgrade&& upgrade) {
  Impl& m = *impl_;
  boost::system::error_code ec;
  const auto local = upgrade.socket.local_endpoint(ec);
  if (ec) return;
  // Onto the network thread's io_context: the descriptor changes hands, not the connection.
  const int fd = upgrade.socket.release(ec);
  if (ec) return;
  tcp::socket socket(m.io);
  socket.assign(local.protocol(), fd, ec);
  if (ec) {
    ::close(fd);
    return;
  }
  asio::post(m.io,
             [&m, socket = std::move(socket), request = std::move(upgrade.request)]() mutable {
               m.on_websocket(std::move(socket), std::move(request));
             });
}

void Server::record_tick(double tick_ms, bool late) {
  impl_->tick_stats.record(tick_ms, late);
}

std::vector<Command> Server::take_commands() {
  Impl& m = *impl_;
  std::vector<Command> out;
  const std::lock_guard lock(m.command_mutex);
  out.swap(m.commands);
  out.reserve(out.size() + m.pending_inputs.size() + m.pending_tracks.size());
  for (const auto& [session, input] : m.pending_inputs)
    out.emplace_back(PlayerInput{session, input});
  m.pending_inputs.clear();
  for (TracksReceived& t : m.pending_tracks) out.emplace_back(std::move(t));
  m.pending_tracks.clear();
  return out;
}

Counters Server::counters() const {
  return impl_->counters.read();
}

}  // namespace throng::net
