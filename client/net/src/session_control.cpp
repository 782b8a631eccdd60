// The TCP control channel: Hello out, then Welcome / Reject / Event / OperatorResult /
// ServerStats / Bye in. Frames are written one at a time from a queue.

#include <string>
#include <utility>
#include <variant>

#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>

#include "session_impl.hpp"

namespace throng::client {

namespace asio = boost::asio;

void Session::Impl::read_tcp(const std::shared_ptr<Connection>& c) {
  c->tcp.async_read_some(
      asio::buffer(c->tcp_buf),
      [self = shared_from_this(), c](const boost::system::error_code& ec, size_t n) {
        if (!self->current(c)) return;
        if (ec) {
          self->lost(c, ec == asio::error::eof ? "server closed the connection"
                                               : "connection lost: " + ec.message());
          return;
        }
        c->parser.feed(std::span<const uint8_t>(c->tcp_buf.data(), n));
        while (self->current(c)) {
          auto next = c->parser.next();
          if (!next) break;
          if (!*next) {
            ++self->io_stats.drops[static_cast<size_t>(next->error())];
            continue;
          }
          self->on_message(c, std::move(**next));
        }
        if (!self->current(c)) return;
        if (c->parser.broken()) {
          ++self->io_stats.drops[static_cast<size_t>(protocol::Drop::Oversized)];
          self->lost(c, "oversized control frame from the server");
          return;
        }
        self->read_tcp(c);
      });
}

void Session::Impl::send_frame(const std::shared_ptr<Connection>& c,
                               const protocol::ControlMessage& m) {
  c->writes.push_back(protocol::encode_frame(m));
  if (!c->writing) write_next(c);
}

void Session::Impl::write_next(const std::shared_ptr<Connection>& c) {
  if (c->writes.empty() || c->closed) {
    c->writing = false;
    return;
  }
  c->writing = true;
  asio::async_write(c->tcp, asio::buffer(c->writes.front()),
                    [self = shared_from_this(), c](const boost::system::error_code& ec, size_t) {
                      c->writing = false;
                      if (!self->current(c)) return;
                      if (ec) {
                        self->lost(c, "connection lost: " + ec.message());
                        return;
                      }
                      c->writes.pop_front();
                      self->write_next(c);
                    });
}

void Session::Impl::notify_event(const protocol::Event& e) {
  std::lock_guard lock(owner_mu);
  if (owner != nullptr && owner->on_event) owner->on_event(e);
}

void Session::Impl::notify_result(const protocol::OperatorResult& r) {
  std::lock_guard lock(owner_mu);
  if (owner != nullptr && owner->on_operator_result) owner->on_operator_result(r);
}

void Session::Impl::send_command(const protocol::OperatorCommand& command) {
  if (!current(conn) || !conn->welcomed) return;  // not connected: nobody to send it to
  send_frame(conn, command);
}

void Session::Impl::on_message(const std::shared_ptr<Connection>& c, protocol::ControlMessage m) {
  auto bad = [this] { ++io_stats.drops[static_cast<size_t>(protocol::Drop::BadType)]; };
  std::visit(
      [&](auto&& msg) {
        using T = std::decay_t<decltype(msg)>;
        if constexpr (std::is_same_v<T, protocol::Welcome>) {
          on_welcome(c, std::move(msg));
        } else if constexpr (std::is_same_v<T, protocol::Reject>) {
          rejected(c, msg);
        } else if constexpr (std::is_same_v<T, protocol::Event>) {
          if (msg.kind == protocol::EventKind::LeaderAssigned) {
            std::lock_guard lock(mu);
            leader = msg.agent_id;
          }
          notify_event(msg);
        } else if constexpr (std::is_same_v<T, protocol::OperatorResult>) {
          notify_result(msg);
        } else if constexpr (std::is_same_v<T, protocol::ServerStats>) {
          std::lock_guard lock(mu);
          server_stats = std::move(msg);
        } else if constexpr (std::is_same_v<T, protocol::Bye>) {
          using protocol::ByeReason;
          const std::string why = msg.text.empty() ? "server said goodbye" : msg.text;
          if (msg.reason == ByeReason::Normal || msg.reason == ByeReason::Kicked) {
            // Sent away on purpose: coming straight back would be rude (and futile).
            teardown(c);
            set_state(ConnectionState::Stopped, why);
            stopped = true;
          } else {
            lost(c, why);  // shutting down, timed out, too slow: try again later
          }
        } else {
          bad();  // Hello, OperatorCommand: only clients send these
        }
      },
      std::move(m));
}

void Session::Impl::on_welcome(const std::shared_ptr<Connection>& c, protocol::Welcome w) {
  if (c->welcomed) {
    ++io_stats.drops[static_cast<size_t>(protocol::Drop::BadValue)];
    return;
  }
  protocol::Quantization q;
  q.min_x = w.scene.min_x;
  q.min_y = w.scene.min_y;
  q.max_x = w.scene.max_x;
  q.max_y = w.scene.max_y;
  q.tick_rate = w.tick_rate;
  if (!q.valid()) {
    ++io_stats.drops[static_cast<size_t>(protocol::Drop::BadValue)];
    lost(c, "server sent a scene this client cannot quantize");
    return;
  }
  boost::system::error_code ec;
  const auto server = c->tcp.remote_endpoint(ec);
  if (ec) {
    lost(c, "connection lost: " + ec.message());
    return;
  }
  const asio::ip::udp::endpoint udp_to(server.address(),
                                       config.udp_port_override.value_or(w.udp_port));
  c->udp.open(udp_to.protocol(), ec);
  if (!ec) c->udp.connect(udp_to, ec);
  if (!ec) c->udp.non_blocking(true, ec);
  if (ec) {
    lost(c, "cannot open the UDP socket: " + ec.message());
    return;
  }
  c->welcomed = true;
  c->q = q;
  c->welcome = w;
  c->receiver.emplace(q, config.decode, counters);
  if (config.decode && config.interpolate) {
    // Each decoded part goes to the render world at once, at its tick's server time.
    c->sink = [this, cp = c.get(), tick_rate = q.tick_rate](
                  uint32_t tick, std::span<const protocol::AgentState> agents,
                  std::span<const uint32_t> removed) {
      const double server_t = static_cast<double>(tick) / tick_rate;
      std::lock_guard lock(mu);
      if (!interp) return;
      interp->note_arrival(server_t, cp->arrival_s);
      interp->push(server_t, agents, removed);
    };
  }
  {
    std::lock_guard lock(mu);
    welcome = std::move(w);
    leader = protocol::kNoAgent;  // a new session: the old leader is not ours any more
    if (config.decode && config.interpolate) {
      interp.emplace(q, config.interpolation_delay_s, config.max_extrapolation_s);
    } else {
      interp.reset();
    }
    if (state != ConnectionState::Stopped) state = ConnectionState::Handshaking;
  }
  c->phase = detail::UdpPhase::Requesting;
  wait_udp(c);
  send_connect_request(c);
  arm_timer(c);
}

}  // namespace throng::client
