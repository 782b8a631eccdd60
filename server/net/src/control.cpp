// The TCP control channel on the server: Hello → Welcome or Reject, operator commands, track
// sets from vision processes, Bye, and what a connection reports about itself (bad frames, a
// full queue, its end).

#include <algorithm>
#include <string>
#include <type_traits>
#include <variant>

#include "address.hpp"
#include "server_impl.hpp"
#include "throng/protocol/camera_name.hpp"
#include "throng/protocol/version.hpp"
#include "ws_connection.hpp"

namespace throng::net {

using detail::Clock;
using detail::Connection;
using protocol::Drop;

void Server::Impl::on_message(const std::shared_ptr<Connection>& c, protocol::ControlMessage m) {
  if (stopping) return;
  if (c->session == 0) {
    if (const auto* hello = std::get_if<protocol::Hello>(&m)) {
      on_hello(c, *hello);
    } else {
      drop(Drop::BadType);
      reject(c, protocol::RejectCode::BadRequest, "the first message must be Hello");
    }
    return;
  }
  const auto it = sessions.find(c->session);
  if (it == sessions.end()) return;
  detail::Session& s = *it->second;
  std::visit(
      [&](auto& msg) {
        using T = std::decay_t<decltype(msg)>;
        if constexpr (std::is_same_v<T, protocol::OperatorCommand>) {
          on_operator_command(s, msg);
        } else if constexpr (std::is_same_v<T, protocol::TrackSet>) {
          on_track_set(s, std::move(msg));
        } else if constexpr (std::is_same_v<T, protocol::Bye>) {
          const uint32_t id = s.id;
          c->session = 0;
          c->close_after_flush();
          remove_session(id);
        } else if constexpr (std::is_same_v<T, protocol::Hello>) {
          drop(Drop::BadValue);  // one Hello per connection
        } else {
          drop(Drop::BadType);  // server → client messages have no business here
        }
      },
      m);
}

void Server::Impl::on_bad_frame(const std::shared_ptr<Connection>&, Drop reason) {
  drop(reason);
}

void Server::Impl::on_bad_message(const std::shared_ptr<Connection>&) {
  detail::AtomicCounters::add(counters.ws_bad_messages);
}

// The WebSocket's acknowledgement (SPEC.md §11): written means the client will read it, in
// order, so the snapshot can serve as a baseline as soon as its last part is out.
void Server::Impl::on_snapshot_written(const std::shared_ptr<Connection>& c, uint16_t seq) {
  const auto it = sessions.find(c->session);
  if (it == sessions.end()) return;
  for (auto& e : it->second->ring) {
    if (e.seq == seq) e.acked = true;
  }
}

void Server::Impl::on_refused(const std::shared_ptr<Connection>&, WsRefusal why) {
  counters.refuse(why);
}

void Server::Impl::hello_answered(Connection& c) {
  if (!c.awaiting_hello) return;
  c.awaiting_hello = false;
  if (c.websocket()) --ws_awaiting_hello;
}

void Server::Impl::on_overflow(const std::shared_ptr<Connection>&) {
  detail::AtomicCounters::add(counters.slow_disconnects);
}

void Server::Impl::on_closed(const std::shared_ptr<Connection>& c) {
  if (c->session != 0) {
    remove_session(c->session);
    c->session = 0;
  }
  hello_answered(*c);
  if (c->websocket()) --ws_connections;
  connections.erase(c);
  if (stopping && connections.empty()) io.stop();
}

void Server::Impl::reject(const std::shared_ptr<Connection>& c, protocol::RejectCode code,
                          std::string reason) {
  hello_answered(*c);
  c->send(protocol::Reject{code, std::move(reason)});
  c->close_after_flush();
}

bool Server::Impl::secret_ok(const std::string& secret, const std::string& given) const {
  if (secret.empty()) return false;
  // Compare keyed hashes of both, in constant time: neither the contents nor the length of
  // the secret leak through timing.
  const auto bytes = [](const std::string& s) {
    return std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(s.data()), s.size());
  };
  const protocol::Mac want = protocol::packet_mac(compare_key, bytes(secret));
  const protocol::Mac got = protocol::packet_mac(compare_key, bytes(given));
  return protocol::mac_equal(want, got);
}

uint32_t Server::Impl::new_session_id() {
  for (;;) {
    uint32_t id = 0;
    protocol::random_bytes(std::span<uint8_t>(reinterpret_cast<uint8_t*>(&id), sizeof id));
    if (id != 0 && !sessions.contains(id)) return id;
  }
}

void Server::Impl::push_command(Command command) {
  const std::lock_guard lock(command_mutex);
  commands.push_back(std::move(command));
}

void Server::Impl::on_hello(const std::shared_ptr<Connection>& c, const protocol::Hello& hello) {
  if (hello.version != protocol::kProtocolVersion) {
    drop(Drop::BadVersion);
    reject(c, protocol::RejectCode::VersionMismatch,
           "protocol version " + std::to_string(hello.version) +
               " not supported; this server speaks " + std::to_string(protocol::kProtocolVersion));
    return;
  }
  // The WebSocket is a window for browsers: it streams snapshots, and takes nothing else.
  if (c->websocket() && hello.role != protocol::Role::Spectator) {
    drop(Drop::NotAllowed);
    reject(c, protocol::RejectCode::BadRequest, "the WebSocket carries spectators only");
    return;
  }
  if (sessions.size() >= config.max_clients) {
    if (c->websocket()) counters.refuse(WsRefusal::Full);
    reject(c, protocol::RejectCode::ServerFull,
           "server full: " + std::to_string(config.max_clients) + " clients");
    return;
  }
  if (c->websocket() && counters.ws_clients.load() >= config.max_ws_clients) {
    counters.refuse(WsRefusal::Full);
    reject(c, protocol::RejectCode::ServerFull,
           "server full: " + std::to_string(config.max_ws_clients) + " WebSocket spectators");
    return;
  }
  if (hello.role == protocol::Role::Operator &&
      !secret_ok(config.operator_secret, hello.credentials)) {
    drop(Drop::NotAllowed);
    reject(c, protocol::RejectCode::BadCredentials,
           config.operator_secret.empty() ? "this server accepts no operators"
                                          : "operator credentials refused");
    return;
  }
  if (hello.role == protocol::Role::Vision && !secret_ok(config.vision_secret, hello.credentials)) {
    drop(Drop::NotAllowed);
    reject(c, protocol::RejectCode::BadCredentials,
           config.vision_secret.empty()
               ? "this server accepts no vision processes (start it with a vision secret)"
               : "vision credentials refused");
    return;
  }

  auto s = std::make_unique<detail::Session>();
  s->id = new_session_id();
  s->role = hello.role;
  s->name = hello.name;
  s->connection = c;
  s->welcomed = Clock::now();

  protocol::TokenContents contents;
  contents.session_id = s->id;
  contents.client_ip = detail::token_ip(c->remote());
  contents.expiry_unix_ms =
      detail::unix_ms_now() + static_cast<uint64_t>(config.token_lifetime_s * 1000.0);
  protocol::Welcome w;
  w.session_id = s->id;
  w.role = hello.role;
  w.tick_rate = quant.tick_rate;
  w.snapshot_rate = config.snapshot_rate;
  w.udp_port = bound_port;
  w.encrypted = config.encrypt && !c->websocket();
  w.budget_bps = config.budget_bps;
  w.token_expiry_unix_ms = contents.expiry_unix_ms;
  w.token = tokens->issue(contents);
  w.session_key = tokens->session_key(w.token);
  w.scene = scene;
  s->key = w.session_key;
  s->next_seq =
      config.first_snapshot_seq == protocol::kNoBaselineSeq ? 0 : config.first_snapshot_seq;

  if (c->websocket()) {
    // No UDP handshake: the connection is the stream, and snapshots flow from the next frame.
    s->transport = detail::Transport::WebSocket;
    s->ws = std::static_pointer_cast<detail::WsConnection>(c);
    s->state = detail::UdpState::Streaming;
    const double rate = config.budget_bps;
    s->bucket = detail::TokenBucket(rate, rate * detail::kBucketSeconds, Clock::now());
    counters.streaming.fetch_add(1);
    counters.ws_clients.fetch_add(1);
  }

  const uint32_t id = s->id;
  hello_answered(*c);
  c->session = id;
  sessions.emplace(id, std::move(s));
  counters.clients.fetch_add(1);
  counters.clients_by_role[static_cast<size_t>(hello.role)].fetch_add(1);
  if (!c->send(w)) return;  // queue too small for the Welcome: the connection is gone
  send_standing(*c);
  if (hello.role == protocol::Role::Player) push_command(PlayerJoined{id, hello.name});
}

void Server::Impl::on_track_set(detail::Session& s, protocol::TrackSet tracks) {
  if (s.role != protocol::Role::Vision) return drop(Drop::NotVision);
  remember_camera(s, tracks.camera);
  detail::AtomicCounters::add(counters.track_sets);  // after: a set counted is a name known
  TracksReceived got{s.id, std::move(tracks), detail::unix_us_now()};
  const std::lock_guard lock(command_mutex);
  // The simulation wants the newest set of each camera; older ones it has not taken are
  // replaced, which also bounds what a fast sender can queue.
  for (TracksReceived& p : pending_tracks) {
    if (p.session == got.session && p.tracks.camera == got.tracks.camera) {
      p = std::move(got);
      detail::AtomicCounters::add(counters.track_sets_coalesced);
      return;
    }
  }
  if (pending_tracks.size() >= config.max_pending_track_sets) {
    detail::AtomicCounters::add(counters.track_sets_coalesced);
    return;
  }
  pending_tracks.push_back(std::move(got));
}

// A name that breaks the rule is no camera an operator could name; its tracks still count (a
// throng-vision older than camera names sends its URI), but nothing can reach it.
void Server::Impl::remember_camera(detail::Session& s, const std::string& camera) {
  const auto has = [](const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  if (has(s.cameras, camera)) return;
  if (!protocol::is_camera_name(camera)) {
    if (has(s.bad_cameras, camera)) return;
    if (s.bad_cameras.size() < kMaxCamerasPerVisionSession) s.bad_cameras.push_back(camera);
    drop(Drop::BadValue);
    return;
  }
  if (s.cameras.size() >= kMaxCamerasPerVisionSession) return;
  const std::lock_guard lock(vision_mutex);
  // Not marked as seen: once another session's cameras are gone, a later set may fit.
  if (vision_cameras.size() >= kMaxVisionCameras) return;
  s.cameras.push_back(camera);
  vision_cameras.push_back({s.id, camera});
}

void Server::Impl::on_operator_command(detail::Session& s, const protocol::OperatorCommand& cmd) {
  const auto answer = [&](bool ok, std::string text) {
    if (auto c = s.connection.lock())
      c->send(protocol::OperatorResult{cmd.request_id, ok, std::move(text)});
  };
  if (s.role != protocol::Role::Operator) {
    drop(Drop::NotAllowed);
    answer(false, "only operators may send commands");
    return;
  }
  if (cmd.op == protocol::OperatorOp::KickClient) {
    const auto target = static_cast<uint32_t>(cmd.arg);
    const auto it = sessions.find(target);
    if (it == sessions.end()) {
      answer(false, "no session " + std::to_string(target));
      return;
    }
    answer(true, "kicked session " + std::to_string(target));  // before: it may be ourselves
    // Look again: answering may have overflowed this operator's queue and ended its session
    // (and the target's, when it kicked itself), which invalidates `it` and `s`.
    if (const auto again = sessions.find(target); again != sessions.end())
      end_session(*again->second, protocol::ByeReason::Kicked, "kicked by an operator");
    return;
  }
  push_command(OperatorRequest{s.id, cmd});
}

}  // namespace throng::net
