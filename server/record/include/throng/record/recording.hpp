#pragma once
// Record and replay (docs/game.md, "Record and replay"): a session file holds the scene and,
// tick by tick, every input the deterministic part of the server consumed — the clients'
// commands and the track sets fusion saw, with their ages — and the world's state hash after
// the tick. Replaying the inputs on a world built from the same scene gives the same world
// tick for tick (the simulator is deterministic for any thread count); the hashes prove it.
//
// The asynchronous parts (cameras, sockets, the wall clock) are outside: what they produced is
// recorded at the point where it entered the tick, not how it was produced.
//
// Format (little-endian, docs/game.md has the byte layout):
//   header  "THRONGRC" u16 version u16 0, str scene_source, u32 n + n bytes scene JSON
//   records u8 kind: 1 tick (u32 length + body + u32 CRC-32 of the body),
//           2 end (u64 ticks, u64 final hash)
// A tick body: u64 tick index, u16 commands, u16 cameras, then each command and camera, then
// u64 state hash. A camera's tracks are written only when its sequence changes; otherwise the
// reader repeats the last ones it read for that camera.

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "throng/fusion/fusion.hpp"
#include "throng/net/server.hpp"
#include "throng/sim/status.hpp"

namespace throng::record {

inline constexpr uint16_t kRecordingVersion = 2;  // 2: tick records carry a CRC-32

// Everything one tick consumed. Commands are in the order they were applied; TracksReceived
// never appears here (remote track sets arrive as `tracks`).
struct TickInputs {
  std::vector<net::Command> commands;
  fusion::TickTracks tracks;
};

struct TickRecord {
  uint64_t tick = 0;  // index of the tick in the session, from 0
  TickInputs inputs;
  uint64_t state_hash = 0;  // after the tick
};

class Recorder {
public:
  // Creates (truncates) the file and writes the header. Errors name the file.
  static sim::Result<std::unique_ptr<Recorder>> create(const std::string& path,
                                                       const std::string& scene_source,
                                                       const std::string& scene_json);
  ~Recorder();  // writes the end record if finish() was not called
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // One tick. A write error is returned once; later calls do nothing (the session goes on).
  sim::Status write(const TickRecord& record);
  sim::Status finish(uint64_t final_hash);
  [[nodiscard]] uint64_t ticks() const { return ticks_; }
  [[nodiscard]] uint64_t bytes() const { return bytes_; }

private:
  Recorder() = default;
  sim::Status put(const std::vector<uint8_t>& bytes);

  std::ofstream out_;
  std::string path_;
  std::map<std::string, uint32_t, std::less<>> last_sequence_;  // per camera
  uint64_t ticks_ = 0;
  uint64_t bytes_ = 0;
  uint64_t last_hash_ = 0;
  bool failed_ = false;
  bool finished_ = false;
};

class Player {
public:
  // Reads the header. Errors (not a recording, another version, truncated) name the file.
  static sim::Result<std::unique_ptr<Player>> open(const std::string& path);

  [[nodiscard]] const std::string& scene_source() const { return scene_source_; }
  [[nodiscard]] const std::string& scene_json() const { return scene_json_; }

  // The next tick; nullopt at the end record (ended() true) or on an error (error() says).
  std::optional<TickRecord> next();
  [[nodiscard]] bool ended() const { return ended_; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] uint64_t recorded_ticks() const { return end_ticks_; }  // from the end record
  [[nodiscard]] uint64_t final_hash() const { return end_hash_; }

private:
  Player() = default;
  std::optional<TickRecord> fail(std::string what);

  std::ifstream in_;
  std::string path_;
  std::string scene_source_;
  std::string scene_json_;
  std::map<std::string, fusion::TrackSet, std::less<>> last_sets_;  // per camera
  bool ended_ = false;
  std::string error_;
  uint64_t ticks_read_ = 0;  // tick records read so far (the end record must agree)
  uint64_t end_ticks_ = 0;
  uint64_t end_hash_ = 0;
};

// Encodes / decodes one tick body (exposed for tests and the fuzzer). `last_sequence` and
// `last_sets` carry the per-camera state described above.
std::vector<uint8_t> encode_tick(const TickRecord& record,
                                 std::map<std::string, uint32_t, std::less<>>& last_sequence);
sim::Result<TickRecord> decode_tick(
    std::span<const uint8_t> body, std::map<std::string, fusion::TrackSet, std::less<>>& last_sets);

}  // namespace throng::record
