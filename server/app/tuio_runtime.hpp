#pragma once
// throng-server's TUIO and show-control OSC output (server/tuio, docs/tuio.md): the flags,
// and what the simulation loop hands the sender thread. (TUIO input, --tuio-in: its flag and
// section are read here, the rest is tuio_input.hpp.)
//
// Wiring into main.cpp:
//   flags:      throng::app::add_tuio_options(app, options.tuio);  // --tuio, --tuio-agents,
//               --tuio-version, --tuio-blobs, --tuio-in
//   start-up:   auto tuio = throng::app::TuioLink::start(scene, options.tuio);  // null when off
//               an error (a bad destination) exits like a network that cannot start
//   every tick, after director.tick() and take_outbox():
//               tuio->after_tick(director, outbox.events, view);
//               (view: the tick's snapshot if the loop took one for the network, else null;
//               on a TUIO frame tick without one the link takes its own)
//   metrics:    tuio->attach_metrics(metrics.registry()) once; tuio->update_metrics() with the
//               status line
//   at exit:    tuio->flush(); spdlog::info("tuio: {}", tuio->summary());
//
// after_tick() costs the tick thread a pointer handed over under a short lock, plus a
// snapshot on frame ticks the network did not want; encoding, pacing and sockets are the
// sender thread's. A receiver that is down is counted (summary), never an error.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "throng/game/director.hpp"
#include "throng/ops/metrics.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/sim/scene.hpp"
#include "throng/sim/status.hpp"
#include "throng/tuio/sender.hpp"
#include "tuio_input.hpp"

namespace throng::app {

struct TuioOptions {
  std::string destinations;  // --tuio HOST:PORT[,HOST:PORT…]; empty: no TUIO
  size_t agents = 0;         // --tuio-agents N: virtual agents as 2Dobj (0: people only)
  int version_flag = 0;      // --tuio-version 1|2 (0: not given; the section's, else 1.1)
  bool blobs_flag = false;   // --tuio-blobs: people as /tuio/2Dblb (TUIO 1.1)
  // Policy without flags, from the scene's optional "tuio" section (read_tuio_section):
  double frame_rate_hz = 30.0;    // frames per second (at most one a tick)
  size_t max_datagram_bytes = 0;  // 0: by destination (4,000 loopback, 1,400 otherwise)
  tuio::SenderConfig sender;      // mapping, object filter (its cap is --tuio-agents), pacing
  TuioInputOptions input;         // --tuio-in and the section's "input" (tuio_input.hpp)
  [[nodiscard]] bool enabled() const { return !destinations.empty(); }
};

void add_tuio_options(CLI::App& app, TuioOptions& options);

// The scene file's optional "tuio" section (docs/tuio.md), into `options`; an unknown key or a
// value out of range is an error naming its JSON path ("tuio/mapping/scale: ..."). The scene
// loader lets the section through unread: it is the server's output policy, not the scene's.
sim::Status read_tuio_section(const std::string& scene_text, TuioOptions& options);

class TuioLink {
public:
  // Null (and no error) when options are not enabled().
  static sim::Result<std::unique_ptr<TuioLink>> start(const sim::SceneDesc& scene,
                                                      const TuioOptions& options);

  void after_tick(game::Director& director, const std::vector<protocol::Event>& events,
                  protocol::ViewPtr view);

  [[nodiscard]] tuio::SenderCounters counters() const { return sender_->counters(); }
  // /metrics: throng_tuio_* families (docs/operations.md). Register once, then update() from
  // the loop (once a second is plenty).
  void attach_metrics(ops::Registry& registry);
  void update_metrics();
  // "frames 300 (skipped 0), datagrams 1200, 2.1 MB, largest 3976 B, sources 109, refused 0…"
  [[nodiscard]] std::string summary() const;
  // Waits (up to 2 s) until what is pending has gone out.
  void flush();
  ~TuioLink();  // flushes, then stops the sender

private:
  TuioLink(std::unique_ptr<tuio::Sender> sender, uint32_t ticks_per_frame, double dt);

  std::unique_ptr<tuio::Sender> sender_;
  uint32_t ticks_per_frame_ = 1;
  double dt_ = 1.0 / 60.0;
  std::vector<tuio::ShowEvent> events_;  // scratch
  struct Metrics {
    ops::Counter *frames = nullptr, *skipped = nullptr, *datagrams = nullptr, *bytes = nullptr;
    ops::Counter *refused = nullptr, *dropped = nullptr, *failed = nullptr;
    ops::Counter *events = nullptr, *events_dropped = nullptr;
    ops::Gauge *sources = nullptr, *largest = nullptr;
  };
  Metrics metrics_;
};

}  // namespace throng::app
