#pragma once
// throng-server's TUIO input (docs/tuio.md, "TUIO input"): a UDP socket that takes /tuio/2Dcur
// bundles from external trackers, each (sender, source) a camera for fusion, its cursors
// tracks on the floor (server/tuio input.hpp does the decoding and the floor transform).
//
//   tracker ──UDP──▶ [socket] ─ reader thread: recv, strict parse, decode (its own decoder)
//                                   │ after each batch: publish an immutable Snapshot
//                                   ▼ (sources, counters: a pointer swap under the mutex)
//   tick thread: collect(tracks) ── copies the pointer, then the newest cursors from it
//                (no parsing behind a lock, no socket, no wait) → director.tick(…, tracks)
//
// A source's set is as old as the time since its bundle arrived (TUIO 1.1 carries no capture
// time). A tracker that goes quiet keeps its last set, ageing, so fusion turns its people
// into ghosts and times them out as it does for a camera that stopped; after kForgetAfterS the
// source is forgotten. Bad datagrams are dropped and counted (by reason), never logged one by
// one; a socket error is counted and the reader carries on.

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "throng/fusion/fusion.hpp"
#include "throng/ops/metrics.hpp"
#include "throng/sim/scene.hpp"
#include "throng/sim/status.hpp"
#include "throng/tuio/input.hpp"

namespace throng::app {

struct TuioInputOptions {
  std::string listen;  // --tuio-in [HOST:]PORT (HOST default 127.0.0.1; PORT 0: any free one)
  // The scene's "tuio"/"input" section (tuio_runtime.cpp reads it). The floor rectangle the
  // unit square covers; absent: the scene bounds.
  std::optional<std::array<double, 2>> origin, size;
  double rotation_deg = 0;
  bool flip_y = true;
  std::optional<std::array<double, 9>> homography;  // replaces origin/size/rotation/flip_y
  size_t max_sources = 64;
  size_t max_cursors = 256;
  [[nodiscard]] bool enabled() const { return !listen.empty(); }
};

// The transform the options say, for this scene's bounds.
sim::Result<tuio::FloorTransform> floor_transform(const sim::SceneDesc& scene,
                                                  const TuioInputOptions& options);

class TuioInput {
public:
  static constexpr double kForgetAfterS = 60.0;  // as remote cameras: past fusion's ghosts

  // Null (no error) when not enabled. Errors: the address does not parse or cannot be bound.
  static sim::Result<std::unique_ptr<TuioInput>> start(const sim::SceneDesc& scene,
                                                       const TuioInputOptions& options);
  ~TuioInput();  // stops the reader
  TuioInput(const TuioInput&) = delete;
  TuioInput& operator=(const TuioInput&) = delete;

  // Tick thread: appends each source's newest set, aged to now.
  void collect(fusion::TickTracks& out);

  [[nodiscard]] uint16_t port() const { return port_; }
  [[nodiscard]] tuio::InputCounters counters() const;
  [[nodiscard]] size_t source_count() const;
  [[nodiscard]] uint64_t receive_errors() const { return receive_errors_.load(); }
  // "datagrams 120, bundles 118, dropped 2 (malformed 1, fseq 1), sources 1, cursors 3"
  [[nodiscard]] std::string summary() const;

  // /metrics: throng_tuio_in_* families (docs/operations.md). Register once, then update()
  // from the loop (once a second is plenty).
  void attach_metrics(ops::Registry& registry);
  void update_metrics();

private:
  TuioInput(int fd, uint16_t port, tuio::InputConfig config);
  void run();
  [[nodiscard]] double now_s() const;
  struct Figures {
    tuio::InputCounters counters;
    size_t sources = 0, cursors = 0;
  };
  [[nodiscard]] Figures figures() const;  // one consistent reading: one snapshot's
  // What the reader had decoded after its last batch; never changed once published.
  struct Snapshot {
    std::map<std::string, tuio::InputSource> sources;
    tuio::InputCounters counters;
    size_t cursors = 0;
  };
  [[nodiscard]] std::shared_ptr<const Snapshot> snapshot() const;
  void publish();  // reader thread

  int fd_ = -1;
  uint16_t port_ = 0;
  std::chrono::steady_clock::time_point start_;
  tuio::InputDecoder decoder_;  // the reader thread's only
  mutable std::mutex mutex_;
  std::shared_ptr<const Snapshot> published_;  // guarded by mutex_
  std::atomic<uint64_t> receive_errors_{0};
  std::atomic<bool> stop_{false};

  struct Metrics {
    ops::Counter* datagrams = nullptr;
    ops::Counter* bundles = nullptr;
    std::array<ops::Counter*, tuio::kInputDropCount> drops{};
    ops::Counter* errors = nullptr;
    ops::Gauge* sources = nullptr;
    ops::Gauge* cursors = nullptr;
  };
  std::optional<Metrics> metrics_;
  std::thread reader_;  // last: started when everything else exists
};

}  // namespace throng::app
