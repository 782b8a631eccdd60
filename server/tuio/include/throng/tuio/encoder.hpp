#pragma once
// TUIO encoding (docs/tuio.md): a frame of agents (a protocol::View, the same quantized
// snapshot the clients get) → OSC bundles as bytes, one datagram per source. Pure: no socket,
// no clock, no thread; the caller says what time the frame is (the sender, sender.hpp, puts
// the bytes on the wire).
//
//                                                  TUIO 1.1                TUIO 2.0
//   real people (tracked, ghosts, remote players)  /tuio/2Dcur (or 2Dblb)  /tuio2/ptr + bnd
//   virtual agents (optional, filtered, capped)    /tuio/2Dobj             /tuio2/tok + bnd
//   (object class id = team * 16 + kind; TUIO 2.0's tu_id = kind << 16 | team)
//
// Each source is one bundle per frame:
//
//   1.1: #bundle 1 | source "throng-crowd-N@host" | alive <ids…> | set …  | fseq <frame>
//   2.0: #bundle 1 | frm <frame> <time> <dim> "throng-crowd:N@host" | ptr/tok, bnd … | alv <ids…>
//
// A source must list every live session id of its own in every bundle, so its size grows with
// the agents it carries: agents are split over as many sources as it takes for every bundle
// (all agents in `set`, the worst case) to stay within max_datagram_bytes. An agent stays in
// the source it was first given until it goes (no flicker of remove-then-add on a receiver);
// a new one takes the first source with room. Sources are never retired: an emptied one goes
// on sending an empty alive at the resend rate.
//
// Per frame a source sends a bundle when its alive list changed or one of its agents moved
// (set holds exactly those agents, quantized state compared with what was last sent), and
// otherwise once every alive_interval_s: then (and on the frame after one of its datagrams
// could not be sent, resend()) with a set for every live id, since reference clients create a
// cursor or object only on its set and a receiver that started late or lost a datagram would
// never see an agent that stands still. fseq counts frames that sent anything: increasing
// (wrapping to 1 after INT32_MAX), shared by the bundles of one frame. Arguments are int32 and
// float32 only (strict receivers drop doubles).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "throng/protocol/snapshot.hpp"
#include "throng/sim/status.hpp"

namespace throng::tuio {

class Writer;  // osc.hpp

// Metres in the scene → TUIO's unit square. u = (x - min_x) / width, v = (y - min_y) / height,
// v → 1 - v when flip_y (TUIO's origin is the top left, y down; the scene's y points up), then
// offset + scale * (u, v), clamped to [0, 1] when clamp.
struct Mapping {
  bool flip_y = true;
  float offset_x = 0.0f, offset_y = 0.0f;
  float scale_x = 1.0f, scale_y = 1.0f;
  bool clamp = true;
};

struct Region {  // metres, scene coordinates
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  [[nodiscard]] bool contains(float x, float y) const {
    return x >= min_x && x <= max_x && y >= min_y && y <= max_y;
  }
};

// Virtual agents as 2Dobj: kinds of agent, in class ids.
enum class ObjectKind : int32_t { Follower = 0, Leader = 1 };
inline constexpr int32_t kClassTeamStride = 16;
constexpr int32_t class_id(uint8_t team, ObjectKind kind) {
  return static_cast<int32_t>(team) * kClassTeamStride + static_cast<int32_t>(kind);
}

// Which virtual agents go out as 2Dobj. Agents already sent keep their place while they pass
// the filter; new ones fill the remaining places in wire-id order.
struct ObjectFilter {
  size_t max_agents = 0;  // 0: none (people only)
  bool followers = true;
  bool leaders = true;
  std::vector<uint8_t> teams;    // empty: every team (0 is "no team")
  std::optional<Region> region;  // absent: the whole scene
};

struct EncoderConfig {
  int version = 1;               // 1: TUIO 1.1; 2: TUIO 2.0
  bool people_as_blobs = false;  // TUIO 1.1: people as /tuio/2Dblb (with a size), not 2Dcur
  float person_radius_m = 0.3f;  // sizes (2Dblb, 2.0's bnd and ptr radius)
  float agent_radius_m = 0.3f;
  // TUIO 2.0's frame time tag: Unix seconds at time_s = 0 (the caller's clock's origin).
  double unix_origin_s = 0;
  size_t max_datagram_bytes = 4000;  // whole UDP payload; at least kMinDatagramBytes
  std::string host = "localhost";    // the "@address" of source names
  std::string source_prefix = "throng-crowd";
  double alive_interval_s = 1.0;  // resend alive this often when nothing changes
  Mapping mapping;
  ObjectFilter objects;
};

// Below this, a source with the longest name could not hold even a few agents.
inline constexpr size_t kMinDatagramBytes = 512;
sim::Status validate(const EncoderConfig& config);

// A source's kind of agent. TUIO 1.1: /tuio/2Dcur, /tuio/2Dobj, /tuio/2Dblb; TUIO 2.0: /tuio2/ptr
// (Cursor and Blob alike) and /tuio2/tok, each with a /tuio2/bnd.
enum class Profile : uint8_t { Cursor = 0, Object = 1, Blob = 2 };

// Exact size of one source's bundle with `alive` ids of which `sets` have a set message (1.1)
// or a ptr/tok + bnd pair (2.0).
size_t bundle_bytes(Profile profile, size_t source_name_length, size_t alive, size_t sets,
                    int version = 1);
// The most agents a source of this name can carry within max_bytes (all of them in set).
size_t source_capacity(Profile profile, size_t source_name_length, size_t max_bytes,
                       int version = 1);

// TUIO 2.0's frame time tag (NTP: seconds since 1900 in the high 32 bits, fraction below).
uint64_t ntp_time_tag(double unix_s);

// TUIO session id of an agent: its wire id (unique for the agent's life), in int32 range.
constexpr int32_t session_id(uint32_t wire_id) {
  return static_cast<int32_t>(wire_id & 0x7fffffffu);
}

// The frame id after `fseq`: past INT32_MAX it wraps to 1, not to 0 or below (a receiver reads
// those as unordered) and not into signed overflow.
constexpr int32_t next_fseq(int32_t fseq) {
  return fseq >= std::numeric_limits<int32_t>::max() || fseq < 0 ? 1 : fseq + 1;
}

struct FrameStats {
  size_t datagrams = 0;
  size_t bytes = 0;
  size_t largest = 0;  // bytes of the largest datagram
  size_t cursors = 0;  // people in the frame
  size_t objects = 0;  // virtual agents sent as 2Dobj
  size_t sets = 0;     // set messages
  size_t sources = 0;  // sources in existence (sent this frame or not)
};

class Encoder {
public:
  // `q` gives the scene bounds (the view's positions are centimetres from their minimum).
  Encoder(const protocol::Quantization& q, EncoderConfig config);

  // One frame at time_s (seconds, non-decreasing). Appends one datagram (a complete bundle) per
  // source that has something to say; returns what it did.
  FrameStats encode(const protocol::View& view, double time_s,
                    std::vector<std::vector<uint8_t>>& out);

  // Scene metres → TUIO coordinates (the configured mapping).
  [[nodiscard]] std::pair<float, float> normalise(float x_m, float y_m) const;

  // The caller could not send datagram `index` of the last encode() (counting from the first
  // it appended): its source sends every live id in set next frame.
  void resend(size_t index);

  [[nodiscard]] int32_t fseq() const { return fseq_; }  // last one sent; 0 before the first
  [[nodiscard]] size_t source_count() const { return sources_.size(); }
  [[nodiscard]] const std::string& source_name(size_t index) const { return sources_[index].name; }
  [[nodiscard]] const EncoderConfig& config() const { return config_; }

private:
  struct Values {  // one agent's TUIO set arguments
    float x = 0, y = 0, vx = 0, vy = 0, angle = 0, turn_speed = 0, accel = 0, turn_accel = 0;
  };
  // x y angle, velocity, rotation speed, acceleration, rotation acceleration: the arguments a
  // 1.1 2Dobj set and a 2.0 tok share after their ids.
  static void add_object_motion(Writer& w, const Values& v);
  // x y angle, width height area, velocity, rotation speed, acceleration, rotation
  // acceleration: what a 1.1 2Dblb set and a 2.0 bnd share after the id.
  static void add_bounds(Writer& w, const Values& v, float width, float height, float area);
  struct Pending {  // a set message of this frame
    int32_t id = 0;
    int32_t class_id = 0;
    uint8_t team = 0;
    Values values;
  };
  struct Source {
    Profile profile = Profile::Cursor;
    std::string name;
    size_t capacity = 0;
    std::vector<int32_t> alive;    // session ids, in the order they came
    std::vector<Pending> pending;  // this frame's set messages
    bool dirty = false;            // alive changed (or new source) since the last bundle
    bool due = false;              // sends a bundle this frame
    bool full = false;             // this frame's bundle has a set for every live id
    bool resend_next = false;      // a datagram of it was not sent: full next frame
    double last_sent_s = -1e300;
  };
  struct Track {
    uint32_t source = 0;
    Profile profile = Profile::Cursor;
    uint64_t seen = 0;            // frame number it was last in
    protocol::AgentState sent{};  // as last sent in a set message
    int32_t class_id = 0;
    bool ever_sent = false;
    // The previous frame's state (sent or not), for the derivatives.
    float speed = 0.0f;       // TUIO units per second
    float turns = 0.0f;       // angle, in turns
    float turn_speed = 0.0f;  // turns per second
    double time_s = 0.0;
  };

  void place(const protocol::AgentState& a, Profile profile, int32_t cls, double time_s);
  uint32_t source_with_room(Profile profile);
  [[nodiscard]] bool passes(const protocol::AgentState& a) const;
  Values values(const protocol::AgentState& a, Track& t, double time_s) const;
  void write_bundle(const Source& s, std::vector<uint8_t>& out);
  void write_bundle_v2(const Source& s, double time_s, std::vector<uint8_t>& out);
  // Size in the mapped unit square of a body of this radius: width, height (TUIO 2Dblb, bnd).
  [[nodiscard]] std::pair<float, float> size_of(float radius_m) const;

  protocol::Quantization q_;
  EncoderConfig config_;
  float width_m_ = 1.0f, height_m_ = 1.0f;
  std::vector<Source> sources_;
  std::unordered_map<uint32_t, Track> tracks_;  // by wire id
  uint64_t frame_ = 0;
  int32_t fseq_ = 0;
  std::vector<uint32_t> datagram_sources_;  // the last encode's datagrams' sources, in order
  std::string types_;                       // scratch: the alive message's type tags
};

// Show-control events as plain OSC messages (not TUIO):
//   /throng/track/enter ,iff  id x y   (TUIO session id; position mapped as TUIO's)
//   /throng/track/leave ,i    id
//   /throng/score       ,ii   team score
//   /throng/mode        ,s    name
struct ShowEvent {
  enum class Kind : uint8_t { TrackEnter, TrackLeave, Score, Mode };
  Kind kind = Kind::TrackEnter;
  int32_t id = 0;          // session id (track events) or team (score)
  int32_t value = 0;       // score
  float x_m = 0, y_m = 0;  // scene metres (track enter)
  std::string text;        // mode name

  static ShowEvent enter(int32_t id, float x_m, float y_m) {
    return {Kind::TrackEnter, id, 0, x_m, y_m, {}};
  }
  static ShowEvent leave(int32_t id) { return {Kind::TrackLeave, id, 0, 0, 0, {}}; }
  static ShowEvent score(int32_t team, int32_t score) {
    return {Kind::Score, team, score, 0, 0, {}};
  }
  static ShowEvent mode(std::string name) { return {Kind::Mode, 0, 0, 0, 0, std::move(name)}; }
};

// One message (not a bundle), ready to send.
std::vector<uint8_t> encode_event(const ShowEvent& event, const Encoder& mapping);

}  // namespace throng::tuio
