#pragma once
// The server's network layer: TCP control channel + UDP snapshot stream (protocol/SPEC.md).
//
// WebSocket spectators (SPEC.md §11) come in on the HTTP port and are handed over with
// adopt_websocket(); they are sessions like the others, with their snapshots on the same
// connection instead of UDP.
//
// Threading: the Server runs its own io_context on its own thread(s). The simulation thread
// only calls publish(), publish_event(), record_tick(), assign_leader(), take_commands(),
// vision_cameras() and send_to_vision(), none of which touches a socket or waits on one: they
// hand data over under a short mutex. A client that stops reading fills its bounded TCP queue
// and is disconnected; UDP sends that would block are dropped and counted. Nobody else slows
// down.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/sim/status.hpp"

namespace throng::net {

struct ServerConfig {
  std::string bind_address = "127.0.0.1";  // loopback unless told otherwise
  uint16_t port = 7777;                    // TCP and UDP; 0: any free port (tests)
  uint32_t max_clients = 2000;
  // WebSocket spectators (SPEC.md §11), of max_clients (a larger figure counts as
  // max_clients): a web page cannot fill the server that players, operators and vision use.
  uint32_t max_ws_clients = 256;
  uint16_t snapshot_rate = 30;      // Hz; must divide the tick rate
  uint32_t budget_bps = 2'000'000;  // per client, UDP payload bits per second
  bool encrypt = false;             // AEAD-seal server → client datagrams
  std::string operator_secret;      // empty: operators are refused
  std::string vision_secret;        // empty: vision processes (Role::Vision) are refused
  // Track sets received but not yet taken by the simulation, per (session, camera) the newest;
  // beyond this many cameras at once further ones are dropped (counted).
  uint32_t max_pending_track_sets = 64;
  double token_lifetime_s = 30.0;
  size_t tcp_queue_bytes = 1u << 20;  // per client; full → disconnect (slow reader)
  double udp_timeout_s = 10.0;        // no valid datagram for this long → session ends
  double handshake_timeout_s = 10.0;  // Welcome → UDP handshake complete (and TCP's Hello)
  double ws_hello_timeout_s = 3.0;    // WebSocket upgrade → Hello (a browser sends it at once)
  // Origins (scheme://host[:port]) whose pages may open the WebSocket besides the page's own
  // (an Origin naming the request's Host); "*" allows any (SPEC.md §11.1).
  std::vector<std::string> ws_allowed_origins;
  double stats_interval_s = 1.0;  // ServerStats to every client
  uint32_t baseline_window = 32;  // snapshots kept per client (Quake III keeps 32)
  // Each session's first snapshot seq. Only tests change it, to cross the u16 wrap (and the
  // seq 0xFFFF that is never used, SPEC.md §6.1) in seconds rather than 36 minutes.
  uint16_t first_snapshot_seq = 0;
};

// One simulated tick's world, quantized, from the simulation thread.
struct Frame {
  uint32_t tick = 0;
  uint64_t tick_time_us = 0;  // wall clock (Unix epoch, µs) when the tick completed
  protocol::ViewPtr view;     // every agent; shared, immutable
};

// Requests from clients, for the simulation thread to apply (take_commands()).
struct PlayerJoined {
  uint32_t session = 0;
  std::string name;
};
struct PlayerLeft {
  uint32_t session = 0;
};
struct PlayerInput {
  uint32_t session = 0;
  protocol::ClientInput input;
};
struct OperatorRequest {
  uint32_t session = 0;
  protocol::OperatorCommand command;
};
// A TrackSet from a vision process (Role::Vision). Newest per (session, camera): a set the
// simulation has not taken yet is replaced by a newer one of the same camera.
struct TracksReceived {
  uint32_t session = 0;
  protocol::TrackSet tracks;
  uint64_t received_unix_us = 0;  // server wall clock when the frame arrived
};
using Command =
    std::variant<PlayerJoined, PlayerLeft, PlayerInput, OperatorRequest, TracksReceived>;

// A camera that a vision session's TrackSets have named (SPEC.md §3.10), known for as long as
// the session lasts: where an operator's RelearnBackground for that name goes. Only names that
// keep the camera-name rule (throng/protocol/camera_name.hpp) are remembered: at most
// kMaxCamerasPerVisionSession per session and kMaxVisionCameras in all, so that neither one
// session nor many can grow the list without bound.
struct VisionCamera {
  uint32_t session = 0;
  std::string camera;
  friend bool operator==(const VisionCamera&, const VisionCamera&) = default;
};
inline constexpr size_t kMaxCamerasPerVisionSession = 16;
inline constexpr size_t kMaxVisionCameras = 64;

struct WebSocketUpgrade;  // throng/net/websocket.hpp

// Why a WebSocket was refused or closed early (Counters::ws_refusals).
enum class WsRefusal : uint8_t {
  Pending,      // the not-yet-Hello'd WebSockets' allowance was full: closed unanswered
  Full,         // max_ws_clients sessions: Reject ServerFull at Hello
  Origin,       // a page of another origin (403)
  Handshake,    // not a valid upgrade, or the peer left before it was answered
  BadMessages,  // too many bad messages within a second: closed
  Count
};
inline constexpr size_t kWsRefusalCount = static_cast<size_t>(WsRefusal::Count);

struct Counters {
  uint32_t clients = 0;     // sessions with a TCP connection
  uint32_t streaming = 0;   // sessions receiving snapshots: past the UDP handshake, or WebSocket
  uint32_t ws_clients = 0;  // sessions on a WebSocket (spectators; also in clients_by_role)
  uint64_t ws_bad_messages = 0;  // WebSocket messages dropped: text, bad channel, bad frame, size
  std::array<uint64_t, kWsRefusalCount> ws_refusals{};  // by WsRefusal
  // Sessions by role, indexed by protocol::Role: spectator, player, operator, vision.
  std::array<uint32_t, 4> clients_by_role{};
  uint64_t track_sets = 0;            // TrackSets accepted from vision sessions
  uint64_t track_sets_coalesced = 0;  // replaced by a newer one (or over the cap) before taken
  uint64_t datagrams_in = 0, datagrams_out = 0, bytes_in = 0, bytes_out = 0;
  uint64_t send_drops = 0;        // UDP sends that would have blocked
  uint64_t slow_disconnects = 0;  // clients dropped for a full queue (TCP or WebSocket)
  uint64_t encodes = 0, encode_cache_hits = 0, full_snapshots = 0;
  double encode_ms = 0;           // total time spent encoding snapshots
  double snapshot_tick_ms = 0;    // network-thread time on snapshot ticks (encodes included)
  uint64_t snapshot_ticks = 0;    // frames that went out to the clients
  uint64_t frames_coalesced = 0;  // frames replaced by a newer one before the network took them
  uint64_t budget_skips = 0;      // client snapshots skipped: bandwidth budget in debt
  uint64_t per_client_views = 0;  // snapshots built per client (viewport or budget short)
  uint64_t views_deferred = 0;    // of those, put off to a later frame (time per frame spent)
  std::array<uint64_t, protocol::kDropCount> drops{};
};

class Server {
public:
  // Binds TCP and UDP on config.bind_address:config.port and starts the network thread.
  static sim::Result<std::unique_ptr<Server>> start(const ServerConfig& config,
                                                    const protocol::SceneInfo& scene,
                                                    const protocol::Quantization& quantization);
  ~Server();  // stops: sends Bye(ShuttingDown), closes sockets, joins the thread
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  [[nodiscard]] uint16_t port() const;  // the bound port (TCP and UDP share it)

  void publish(Frame frame);  // every tick or every snapshot tick; sends at snapshot_rate
  void publish_event(const protocol::Event& event);               // to every client
  void assign_leader(uint32_t session, uint32_t leader_wire_id);  // player's LeaderAssigned
  void send_operator_result(uint32_t session, const protocol::OperatorResult& result);
  // The vision sessions' cameras, in the order they were first named. Any thread.
  [[nodiscard]] std::vector<VisionCamera> vision_cameras() const;
  // Forwards an operator's command to a vision session (RelearnBackground: SPEC.md §3.6); a
  // session that is gone, or not a vision process, gets nothing. Any thread.
  void send_to_vision(uint32_t session, const protocol::OperatorCommand& command);
  void record_tick(double tick_ms, bool late);  // feeds ServerStats
  // From any thread (the HTTP server's): the connection is answered and served on the
  // network thread. Refused (closed unanswered, counted) when the few WebSockets that have
  // not said Hello yet are all there may be, or when stopping; 403 for another origin's page.
  void adopt_websocket(WebSocketUpgrade&& upgrade);
  std::vector<Command> take_commands();

  [[nodiscard]] Counters counters() const;

private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace throng::net
