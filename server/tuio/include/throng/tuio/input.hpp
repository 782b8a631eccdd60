#pragma once
// TUIO input (docs/tuio.md, "TUIO input"): /tuio/2Dcur bundles from an external tracker (a
// depth camera, a LiDAR tracker, another vision system) → cursors on the floor, per source.
// Pure: no socket, no clock, no thread (server/app/tuio_input.* owns those and hands the
// sources to fusion as cameras).
//
// A source is (sender address, TUIO source name): two trackers on one host, or one tracker
// restarted on a new port, are different sources. Each accepted bundle replaces its source's
// cursors with those in its alive list (a cursor missing from alive is gone), at the
// positions of their latest set. A bundle is taken whole or dropped whole, with one reason:
//
//   malformed         the strict OSC reader refused it (osc_reader.hpp)
//   not_bundle        a lone message (TUIO is bundles only)
//   unknown_profile   a message to anything but /tuio/2Dcur (2Dobj, 2Dblb, TUIO 2.0, …)
//   wrong_types       a known command with the wrong argument types, or an unknown command
//   incomplete        no alive or no fseq, or either of them twice
//   bad_value         a position or velocity that is not finite, a source name too long
//   fseq              a positive fseq below the source's last positive one (late); equal is
//                     accepted (the same frame again), 0 and below (-1: TUIO's "redundant
//                     bundle") are unordered and accepted, and a jump back by more than
//                     kFseqRestart counts as the tracker restarting, not as late
//   too_many_sources  a new source beyond max_sources
//   too_many_cursors  an alive list longer than max_cursors
//
// Positions go through a FloorTransform: TUIO's unit square → floor metres.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "throng/sim/status.hpp"
#include "throng/tuio/osc_reader.hpp"

namespace throng::tuio {

// (x, y, w) = H · (u, v, 1); floor point (x / w, y / w) in metres. Velocities through the
// Jacobian at the point (a homography is not linear: the same TUIO velocity is a different
// floor velocity in different places).
class FloorTransform {
public:
  // The unit square onto the rectangle with a corner at origin (metres), sides size (metres),
  // turned by rotation_rad (counter-clockwise) about origin; flip_y: v → 1 − v first (TUIO's
  // y points down, the floor's up). The default for input is the output's inverse: origin the
  // scene bounds' minimum, size their extent, no rotation, flipped.
  static FloorTransform rectangle(double origin_x, double origin_y, double size_x, double size_y,
                                  double rotation_rad, bool flip_y);
  // Row-major 3×3; refused when not finite or singular.
  static sim::Result<FloorTransform> homography(const std::array<double, 9>& h);

  // False when the point maps to infinity (w ≈ 0) or to something not finite.
  bool map(double u, double v, double& x, double& y) const;
  bool map_velocity(double u, double v, double du, double dv, double& vx, double& vy) const;
  [[nodiscard]] const std::array<double, 9>& matrix() const { return h_; }

private:
  std::array<double, 9> h_{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

enum class InputDrop : uint8_t {
  Malformed,
  NotBundle,
  UnknownProfile,
  WrongTypes,
  Incomplete,
  BadValue,
  Fseq,
  TooManySources,
  TooManyCursors,
};
inline constexpr size_t kInputDropCount = 9;
const char* input_drop_name(InputDrop d);  // "malformed", "not_bundle", … (metric labels)

inline constexpr int32_t kFseqRestart = 100;  // as the reference TUIO client

struct InputConfig {
  FloorTransform transform;
  size_t max_sources = 64;   // as remote cameras (server/app RemoteTracks)
  size_t max_cursors = 256;  // per source; fusion's max_people is 256 in all
};

// One cursor on the floor: metres and metres per second.
struct FloorCursor {
  uint32_t id = 0;  // the TUIO session id
  float x = 0, y = 0, vx = 0, vy = 0;
};

struct InputSource {
  std::string name;                  // "tuio:ADDR:PORT/SOURCE" (SOURCE empty for TUIO 1.0 senders)
  uint32_t sequence = 0;             // +1 per accepted bundle; back to 1 when the tracker restarted
  double received_s = 0;             // when its last bundle was accepted (the caller's clock)
  std::vector<FloorCursor> cursors;  // by id
};

struct InputCounters {
  uint64_t datagrams = 0;
  uint64_t bundles = 0;  // accepted
  std::array<uint64_t, kInputDropCount> drops{};
};

class InputDecoder {
public:
  explicit InputDecoder(InputConfig config);

  // One datagram from `sender` ("ADDR:PORT") at now_s (seconds, any origin, non-decreasing).
  // Nothing, or why the whole datagram was dropped (also counted).
  std::optional<InputDrop> receive(std::string_view sender, std::span<const uint8_t> datagram,
                                   double now_s);
  // Sources with no bundle for longer than `after_s` are forgotten.
  void forget_older_than(double now_s, double after_s);

  [[nodiscard]] const std::map<std::string, InputSource>& sources() const { return out_; }
  [[nodiscard]] const InputCounters& counters() const { return counters_; }
  [[nodiscard]] size_t cursor_count() const;

private:
  struct Raw {  // a cursor in TUIO units, as last set
    float u = 0, v = 0, du = 0, dv = 0;
    bool has_set = false;
  };
  struct State {
    int32_t last_fseq = 0;
    bool has_fseq = false;
    std::map<uint32_t, Raw> cursors;
  };
  std::optional<InputDrop> apply(std::string_view sender, double now_s);

  InputConfig config_;
  OscPacket packet_;  // scratch
  std::map<std::string, State> state_;
  std::map<std::string, InputSource> out_;
  InputCounters counters_;
  std::vector<uint32_t> alive_;  // scratch
  struct Set {
    uint32_t id;
    Raw raw;
  };
  std::vector<Set> sets_;  // scratch
};

}  // namespace throng::tuio
