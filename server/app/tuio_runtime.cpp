#include "tuio_runtime.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <spdlog/spdlog.h>

#include "throng/net/world_bridge.hpp"

namespace throng::app {

void add_tuio_options(CLI::App& app, TuioOptions& options) {
  app.add_option("--tuio", options.destinations,
                 "Send TUIO 1.1 (people as /tuio/2Dcur) and show-control OSC to these UDP "
                 "destinations: HOST:PORT[,HOST:PORT...] (TUIO's port is 3333)");
  app.add_option("--tuio-agents", options.agents,
                 "Virtual agents sent as /tuio/2Dobj, at most (0: people only)")
      ->check(CLI::Range(size_t{0}, size_t{1000000}))
      ->capture_default_str();
}

sim::Result<std::unique_ptr<TuioLink>> TuioLink::start(const sim::SceneDesc& scene,
                                                       const TuioOptions& options) {
  if (!options.enabled()) return std::unique_ptr<TuioLink>();
  auto endpoints = tuio::parse_endpoints(options.destinations);
  if (!endpoints) return endpoints.error();
  auto destinations = tuio::open_destinations(*endpoints);
  if (!destinations) return destinations.error();
  std::vector<std::string> described;
  for (const tuio::Destination& d : *destinations) {
    described.push_back(d.name + " (datagrams ≤ " + std::to_string(d.max_datagram_bytes) + " B)");
  }
  tuio::SenderConfig config = options.sender;
  config.encoder.objects.max_agents = options.agents;
  config.encoder.host.clear();  // each destination's local address
  auto sender = tuio::Sender::start(net::quantization_for(scene), config, std::move(*destinations));
  if (!sender) return sender.error();
  const double dt = scene.sim.dt;
  const double rate = std::clamp(options.frame_rate_hz, 1.0, 1.0 / dt);
  const auto ticks = static_cast<uint32_t>(std::max(1.0, std::round(1.0 / (dt * rate))));
  spdlog::info("tuio: sending TUIO 1.1 to {}, {:.0f} frames/s, people as /tuio/2Dcur, {}",
               fmt::join(described, ", "), 1.0 / (dt * ticks),
               options.agents > 0
                   ? "up to " + std::to_string(options.agents) + " virtual agents as /tuio/2Dobj"
                   : std::string("no virtual agents (--tuio-agents)"));
  return std::unique_ptr<TuioLink>(new TuioLink(std::move(*sender), ticks, dt));
}

TuioLink::TuioLink(std::unique_ptr<tuio::Sender> sender, uint32_t ticks_per_frame, double dt)
    : sender_(std::move(sender)), ticks_per_frame_(ticks_per_frame), dt_(dt) {}

void TuioLink::flush() {
  (void)sender_->wait_idle(2.0);
}

TuioLink::~TuioLink() {
  if (sender_) flush();
}

void TuioLink::after_tick(game::Director& director, const std::vector<protocol::Event>& events,
                          protocol::ViewPtr view) {
  events_.clear();
  for (const protocol::Event& e : events) {
    switch (e.kind) {
      case protocol::EventKind::TrackAppeared: {
        if (!e.text.empty()) break;  // "returned": a ghost seen again, not a new person
        const auto agent = director.bridge().agent_of(e.agent_id);
        if (!agent) break;
        for (const fusion::Person& p : director.fusion().people()) {
          if (p.agent.packed() == agent->packed()) {
            events_.push_back(
                tuio::ShowEvent::enter(tuio::session_id(e.agent_id), p.position.x, p.position.y));
            break;
          }
        }
        break;
      }
      case protocol::EventKind::TrackLost:
        events_.push_back(tuio::ShowEvent::leave(tuio::session_id(e.agent_id)));
        break;
      case protocol::EventKind::Score:
        events_.push_back(tuio::ShowEvent::score(static_cast<int32_t>(e.agent_id), e.value));
        break;
      case protocol::EventKind::ModeChange:
        events_.push_back(tuio::ShowEvent::mode(e.text));
        break;
      default:
        break;
    }
  }
  if (!events_.empty()) sender_->submit(std::move(events_));
  const uint32_t tick = director.wire_tick();
  if (tick % ticks_per_frame_ != 0) return;
  if (!view) view = director.snapshot();
  sender_->submit(std::move(view), static_cast<double>(tick) * dt_);
}

std::string TuioLink::summary() const {
  const tuio::SenderCounters c = sender_->counters();
  const double frames = c.frames > 0 ? static_cast<double>(c.frames) : 1.0;
  return fmt::format(
      "frames {} (skipped {}), datagrams {}, {:.1f} kB, largest {} B, sources {}, events {} "
      "(dropped {}), refused {}, dropped {}, failed {}, encode {:.3f} ms/frame, send {:.3f} "
      "ms/frame",
      c.frames, c.frames_skipped, c.datagrams, static_cast<double>(c.bytes) / 1000.0,
      c.largest_datagram, c.sources, c.events, c.events_dropped, c.refused, c.dropped, c.failed,
      c.encode_seconds * 1000.0 / frames, c.send_seconds * 1000.0 / frames);
}

}  // namespace throng::app
