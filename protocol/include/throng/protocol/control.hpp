#pragma once
// TCP control channel (SPEC.md §3): length-prefixed frames, one message each. Reliable and
// ordered; used for the handshake, events, operator commands, server stats and goodbye. The
// world itself travels over UDP (packet.hpp).

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "throng/protocol/expected.hpp"
#include "throng/protocol/version.hpp"

namespace throng::protocol {

inline constexpr size_t kTokenBytes = 76;  // ConnectToken, opaque to clients (crypto.hpp)
inline constexpr size_t kSessionKeyBytes = 32;

// Vision: a vision process (throng-vision) that sends TrackSets; it never streams UDP.
enum class Role : uint8_t { Spectator = 0, Player = 1, Operator = 2, Vision = 3 };

struct Hello {  // client → server, first frame
  uint16_t version = kProtocolVersion;
  Role role = Role::Spectator;
  std::string name;         // ≤ kMaxNameBytes, shown to operators
  std::string credentials;  // operator's or vision process's shared secret; else empty
};

struct WallInfo {
  float ax = 0, ay = 0, bx = 0, by = 0;
};
struct ZoneInfo {
  std::string name;
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};
struct TeamInfo {
  uint8_t id = 0;  // 1..255; 0 means no team on the wire
  std::string name;
  uint32_t color_rgb = 0;  // 0xRRGGBB
};
struct SceneInfo {
  std::string name;
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  std::vector<WallInfo> walls;
  std::vector<ZoneInfo> zones;
  std::vector<TeamInfo> teams;
  friend bool operator==(const SceneInfo&, const SceneInfo&) = default;
};

struct Welcome {  // server → client: accepted
  uint32_t session_id = 0;
  Role role = Role::Spectator;
  uint16_t tick_rate = 60;
  uint16_t snapshot_rate = 30;
  uint16_t udp_port = 0;
  bool encrypted = false;  // server → client datagrams are AEAD-sealed
  uint32_t budget_bps = 0;
  uint64_t token_expiry_unix_ms = 0;
  std::array<uint8_t, kTokenBytes> token{};
  std::array<uint8_t, kSessionKeyBytes> session_key{};
  SceneInfo scene;
};

enum class RejectCode : uint8_t {
  VersionMismatch = 0,
  ServerFull = 1,
  BadCredentials = 2,
  BadRequest = 3,
  ShuttingDown = 4,
};
struct Reject {  // server → client, then the server closes
  RejectCode code = RejectCode::BadRequest;
  std::string reason;  // for people: "protocol version 2 not supported; this server speaks 1"
};

enum class EventKind : uint8_t {
  AgentAppeared = 0,
  AgentLost = 1,
  TrackAppeared = 2,
  TrackLost = 3,
  Score = 4,
  ModeChange = 5,
  LeaderAssigned = 6,  // agent_id is the player's own leader
  Notice = 7,          // text only
  RoundStarted = 8,
  RoundEnded = 9,  // value: winning team (0: none); text says who
  Ghost = 10,      // agent_id became a ghost (a tracked person the cameras lost for now)
  ExitFlow = 11,   // value: agents through the exit so far; text: the exit's name
};
struct Event {  // server → client, reliable
  EventKind kind = EventKind::Notice;
  uint32_t tick = 0;
  uint32_t agent_id = 0;
  int32_t value = 0;  // score for Score (agent_id: the team), mode for ModeChange: SPEC.md §3.5
  std::string text;
};

enum class OperatorOp : uint8_t {
  Pause = 0,
  Resume = 1,
  SetMode = 2,        // text: mode name ("installation", "herding", "evacuation"); else arg
  SpawnAgents = 3,    // arg: count, at (x, y) within radius (0: a disc at about 2 agents/m²)
  DespawnAgent = 4,   // arg: wire id
  KickClient = 5,     // arg: session id
  Reset = 6,          // rebuild the world from the scene
  DespawnArea = 7,    // remove the virtual agents in the disc (x, y, radius)
  SetForceParam = 8,  // text: parameter name as in the scene's "forces" section; value
  MoveZone = 9,       // text: zone name; (x, y): its new centre
  // text: camera name (empty: every camera). The vision stage's, not the world's: the server
  // answers it where the cameras are and forwards it to the vision processes that own them.
  RelearnBackground = 10,
};
// Ops 0 … kOperatorOpCount − 1 decode; an op appended to the enum counts here too.
inline constexpr uint8_t kOperatorOpCount = 11;
struct OperatorCommand {  // operator → server; server → vision (RelearnBackground only)
  uint32_t request_id = 0;
  OperatorOp op = OperatorOp::Pause;
  int32_t arg = 0;
  float x = 0, y = 0;
  std::string text;
  // On the wire after y (SPEC.md §3.6); last here so that older aggregate initialisers keep
  // their meaning.
  float radius = 0;
  float value = 0;
};
struct OperatorResult {  // server → operator
  uint32_t request_id = 0;
  bool ok = false;
  std::string message;
};

struct ServerStats {  // server → every client, about once a second
  uint64_t ticks = 0;
  uint64_t late_ticks = 0;
  float tick_ms_p50 = 0, tick_ms_p99 = 0;  // over the last stats interval
  uint32_t clients = 0;
  uint64_t datagrams_in = 0, datagrams_out = 0;
  uint64_t bytes_in = 0, bytes_out = 0;
  uint64_t encodes = 0, encode_cache_hits = 0;
  std::array<uint64_t, kDropCount> drops{};  // by Drop reason
};

enum class ByeReason : uint8_t {
  Normal = 0,
  Timeout = 1,
  Kicked = 2,
  ShuttingDown = 3,
  SlowReader = 4
};
struct Bye {
  ByeReason reason = ByeReason::Normal;
  std::string text;
};

// Tracks from a vision process (role Vision) → server, SPEC.md §3.10. Floor coordinates.
enum class TrackState : uint8_t { Tentative = 0, Confirmed = 1, Lost = 2 };
struct TrackInfo {
  uint32_t id = 0;  // the camera's track id
  TrackState state = TrackState::Tentative;
  float x = 0, y = 0;    // m, finite
  float vx = 0, vy = 0;  // m/s, finite
  friend bool operator==(const TrackInfo&, const TrackInfo&) = default;
};
struct TrackSet {
  std::string camera;             // ≤ kMaxNameBytes: which camera of the vision process
  uint32_t sequence = 0;          // increasing per camera
  uint64_t capture_unix_us = 0;   // when the frame was captured, µs since the Unix epoch
  std::vector<TrackInfo> tracks;  // ≤ kMaxTracks
  friend bool operator==(const TrackSet&, const TrackSet&) = default;
};

// The variant index + 1 is the wire type (SPEC.md §3.1): append, never reorder.
using ControlMessage = std::variant<Hello, Welcome, Reject, Event, OperatorCommand, OperatorResult,
                                    ServerStats, Bye, TrackSet>;

// One complete frame: u32 length (LE, of what follows), u8 type, body.
std::vector<uint8_t> encode_frame(const ControlMessage& message);

// Incremental parser for a TCP byte stream. A frame longer than the cap is an error that ends
// the stream (the length prefix cannot be trusted past it); any other bad frame is reported
// and skipped, since its length told us where the next one starts.
class FrameParser {
public:
  explicit FrameParser(size_t max_frame_bytes = kMaxFrameBytes) : max_(max_frame_bytes) {}
  void feed(std::span<const uint8_t> bytes);
  // Next complete message, a drop reason for a bad frame, or nullopt when more bytes are needed.
  std::optional<Expected<ControlMessage>> next();
  [[nodiscard]] bool broken() const { return broken_; }  // oversized frame seen: close
  [[nodiscard]] size_t buffered() const { return buf_.size() - head_; }

private:
  size_t max_;
  std::vector<uint8_t> buf_;
  size_t head_ = 0;
  bool broken_ = false;
};

// Decodes one frame body (type byte + body, no length prefix).
Expected<ControlMessage> decode_message(std::span<const uint8_t> type_and_body);

}  // namespace throng::protocol
