#include "tuio_runtime.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "throng/net/world_bridge.hpp"

namespace throng::app {

namespace {

using nlohmann::json;

// A JSON number that converts to a finite float (1e300 does not: out of float's range).
bool finite_float(const json& v) {
  if (!v.is_number()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && std::fabs(d) <= std::numeric_limits<float>::max();
}

// One JSON object of the "tuio" section: every key must be known; values range-checked. The
// first error wins (later reads are skipped), and names the key's path.
class Section {
public:
  Section(const json& j, std::string path, std::initializer_list<const char*> keys, sim::Status& st)
      : j_(j), path_(std::move(path)), st_(st) {
    if (!j.is_object()) {
      fail("", "expected an object");
      return;
    }
    for (const auto& [key, value] : j.items()) {
      bool known = false;
      for (const char* k : keys) known = known || key == k;
      if (!known) fail(key, "unknown key");
    }
  }
  [[nodiscard]] const json* find(const char* key) const {
    if (!st_.ok()) return nullptr;
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  [[nodiscard]] std::string path(const char* key) const { return path_ + "/" + key; }
  void number(const char* key, double lo, double hi, double& out) {
    if (const json* v = find(key)) {
      if (!v->is_number() || !(v->get<double>() >= lo && v->get<double>() <= hi)) {
        fail(key, "expected a number in " + fmt::format("[{}, {}]", lo, hi));
      } else {
        out = v->get<double>();
      }
    }
  }
  void number(const char* key, double lo, double hi, float& out) {
    double d = out;
    number(key, lo, hi, d);
    out = static_cast<float>(d);
  }
  void integer(const char* key, uint64_t lo, uint64_t hi, size_t& out) {
    if (const json* v = find(key)) {
      if (!v->is_number_unsigned() || v->get<uint64_t>() < lo || v->get<uint64_t>() > hi) {
        fail(key, fmt::format("expected an integer in [{}, {}]", lo, hi));
      } else {
        out = static_cast<size_t>(v->get<uint64_t>());
      }
    }
  }
  void boolean(const char* key, bool& out) {
    if (const json* v = find(key)) {
      if (!v->is_boolean()) {
        fail(key, "expected true or false");
      } else {
        out = v->get<bool>();
      }
    }
  }
  // [a, b]: two finite numbers.
  void pair(const char* key, float& a, float& b) {
    if (const json* v = find(key)) {
      if (!v->is_array() || v->size() != 2 || !finite_float((*v)[0]) || !finite_float((*v)[1])) {
        fail(key, "expected [x, y] (finite numbers)");
      } else {
        a = (*v)[0].get<float>();
        b = (*v)[1].get<float>();
      }
    }
  }
  void fail(const std::string& key, const std::string& why) {
    if (!st_.ok()) return;
    st_ = sim::Status::error(sim::ErrorCode::InvalidScene,
                             (key.empty() ? path_ : path_ + "/" + key) + ": " + why);
  }

private:
  const json& j_;
  std::string path_;
  sim::Status& st_;
};

}  // namespace

sim::Status read_tuio_section(const std::string& scene_text, TuioOptions& options) {
  const json doc = json::parse(scene_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) return sim::Status::success();  // the loader said
  const auto it = doc.find("tuio");
  if (it == doc.end()) return sim::Status::success();
  sim::Status st;
  tuio::SenderConfig& sc = options.sender;
  tuio::EncoderConfig& ec = sc.encoder;
  Section root(*it, "tuio",
               {"frame_rate", "alive_interval", "max_datagram_bytes", "source_prefix", "mapping",
                "objects", "pacing", "version", "people", "input"},
               st);
  if (const json* v = root.find("version")) {
    if (!v->is_number_unsigned() || (v->get<uint64_t>() != 1 && v->get<uint64_t>() != 2)) {
      root.fail("version", "expected 1 (TUIO 1.1) or 2 (TUIO 2.0)");
    } else {
      ec.version = static_cast<int>(v->get<uint64_t>());
    }
  }
  if (const json* v = root.find("people")) {
    if (!v->is_string() || (*v != "cursors" && *v != "blobs")) {
      root.fail("people", R"(expected "cursors" (/tuio/2Dcur) or "blobs" (/tuio/2Dblb))");
    } else {
      ec.people_as_blobs = *v == "blobs";
    }
  }
  root.number("frame_rate", 1.0, 1000.0, options.frame_rate_hz);
  root.number("alive_interval", 0.05, 60.0, ec.alive_interval_s);
  root.integer("max_datagram_bytes", 0, 65507, options.max_datagram_bytes);
  if (options.max_datagram_bytes != 0 && options.max_datagram_bytes < tuio::kMinDatagramBytes) {
    root.fail("max_datagram_bytes", "expected 0 (by destination) or 512 … 65507");
  }
  if (const json* v = root.find("source_prefix")) {
    const bool ok = v->is_string() && !v->get<std::string>().empty() &&
                    v->get<std::string>().size() <= 100 &&
                    v->get<std::string>().find_first_not_of(
                        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.") ==
                        std::string::npos;
    if (ok) {
      ec.source_prefix = v->get<std::string>();
    } else {
      root.fail("source_prefix", "expected 1 … 100 of A-Z a-z 0-9 - _ .");
    }
  }
  if (const json* v = root.find("mapping")) {
    Section m(*v, root.path("mapping"), {"flip_y", "offset", "scale", "clamp"}, st);
    m.boolean("flip_y", ec.mapping.flip_y);
    m.boolean("clamp", ec.mapping.clamp);
    m.pair("offset", ec.mapping.offset_x, ec.mapping.offset_y);
    m.pair("scale", ec.mapping.scale_x, ec.mapping.scale_y);
    if (st.ok() && (ec.mapping.scale_x == 0.0f || ec.mapping.scale_y == 0.0f ||
                    !std::isfinite(ec.mapping.scale_x) || !std::isfinite(ec.mapping.scale_y))) {
      m.fail("scale", "expected two finite, non-zero numbers");
    }
  }
  if (const json* v = root.find("objects")) {
    Section o(*v, root.path("objects"), {"followers", "leaders", "teams", "region"}, st);
    o.boolean("followers", ec.objects.followers);
    o.boolean("leaders", ec.objects.leaders);
    if (const json* t = o.find("teams")) {
      ec.objects.teams.clear();
      if (!t->is_array()) o.fail("teams", "expected a list of team ids 0 … 255");
      for (const json& team : t->is_array() ? *t : json::array()) {
        if (!team.is_number_unsigned() || team.get<uint64_t>() > 255) {
          o.fail("teams", "expected a list of team ids 0 … 255");
          break;
        }
        ec.objects.teams.push_back(static_cast<uint8_t>(team.get<uint64_t>()));
      }
    }
    if (const json* r = o.find("region")) {
      const bool ok =
          r->is_array() && r->size() == 4 &&
          std::all_of(r->begin(), r->end(), [](const json& x) { return finite_float(x); });
      tuio::Region region;
      if (ok) {
        region = {(*r)[0].get<float>(), (*r)[1].get<float>(), (*r)[2].get<float>(),
                  (*r)[3].get<float>()};
      }
      if (!ok || !(region.min_x < region.max_x && region.min_y < region.max_y)) {
        o.fail("region", "expected [min_x, min_y, max_x, max_y] in metres, min < max");
      } else {
        ec.objects.region = region;
      }
    }
  }
  if (const json* v = root.find("input")) {
    TuioInputOptions& in = options.input;
    Section i(*v, root.path("input"),
              {"listen", "origin", "size", "rotation", "flip_y", "homography", "max_sources",
               "max_cursors"},
              st);
    if (const json* l = i.find("listen")) {
      if (!l->is_string() || l->get<std::string>().empty()) {
        i.fail("listen", "expected \"[HOST:]PORT\"");
      } else if (in.listen.empty()) {  // --tuio-in wins
        in.listen = l->get<std::string>();
      }
    }
    float ox = 0, oy = 0, sx = 0, sy = 0;
    if (i.find("origin")) {
      i.pair("origin", ox, oy);
      in.origin = std::array<double, 2>{ox, oy};
    }
    if (i.find("size")) {
      i.pair("size", sx, sy);
      if (st.ok() && (sx == 0.0f || sy == 0.0f)) i.fail("size", "expected two non-zero numbers");
      in.size = std::array<double, 2>{sx, sy};
    }
    i.number("rotation", -360.0, 360.0, in.rotation_deg);
    i.boolean("flip_y", in.flip_y);
    if (const json* h = i.find("homography")) {
      const bool ok =
          h->is_array() && h->size() == 9 &&
          std::all_of(h->begin(), h->end(), [](const json& x) { return finite_float(x); });
      if (!ok) {
        i.fail("homography", "expected 9 finite numbers (a 3x3 matrix, row by row)");
      } else if (i.find("origin") || i.find("size") || i.find("rotation") || i.find("flip_y")) {
        i.fail("homography", "give either a homography or origin/size/rotation/flip_y");
      } else {
        std::array<double, 9> m{};
        for (size_t k = 0; k < 9; ++k) m[k] = (*h)[k].get<double>();
        if (auto t = tuio::FloorTransform::homography(m); !t) {
          i.fail("homography", t.error().message);
        } else {
          in.homography = m;
        }
      }
    }
    i.integer("max_sources", 1, 1024, in.max_sources);
    i.integer("max_cursors", 1, 4096, in.max_cursors);
  }
  if (const json* v = root.find("pacing")) {
    Section p(*v, root.path("pacing"), {"window", "burst_bytes"}, st);
    p.number("window", 0.0, 1.0, sc.pacing.window_s);
    p.integer("burst_bytes", 1500, 16u << 20, sc.pacing.burst_bytes);
  }
  return st;
}

void add_tuio_options(CLI::App& app, TuioOptions& options) {
  app.add_option("--tuio", options.destinations,
                 "Send TUIO 1.1 (people as /tuio/2Dcur) and show-control OSC to these UDP "
                 "destinations: HOST:PORT[,HOST:PORT...] (TUIO's port is 3333)");
  app.add_option("--tuio-agents", options.agents,
                 "Virtual agents sent as /tuio/2Dobj, at most (0: people only)")
      ->check(CLI::Range(size_t{0}, size_t{1000000}))
      ->capture_default_str();
  app.add_option("--tuio-version", options.version_flag,
                 "TUIO version to send: 1 (TUIO 1.1, the default) or 2 (TUIO 2.0: /tuio2/frm, "
                 "ptr, tok, bnd, alv)")
      ->check(CLI::IsMember({1, 2}));
  app.add_flag("--tuio-blobs", options.blobs_flag,
               "TUIO 1.1: people as /tuio/2Dblb (with their size) instead of /tuio/2Dcur");
  app.add_option("--tuio-in", options.input.listen,
                 "Accept TUIO 1.1 /tuio/2Dcur from external trackers on this UDP [HOST:]PORT "
                 "(HOST defaults to 127.0.0.1; 0.0.0.0 for every interface): a frame source "
                 "for fusion");
}

sim::Result<std::unique_ptr<TuioLink>> TuioLink::start(const sim::SceneDesc& scene,
                                                       const TuioOptions& options) {
  if (!options.enabled()) return std::unique_ptr<TuioLink>();
  auto endpoints = tuio::parse_endpoints(options.destinations);
  if (!endpoints) return endpoints.error();
  auto destinations = tuio::open_destinations(*endpoints, options.max_datagram_bytes);
  if (!destinations) return destinations.error();
  std::vector<std::string> described;
  for (const tuio::Destination& d : *destinations) {
    described.push_back(d.name + " (datagrams ≤ " + std::to_string(d.max_datagram_bytes) + " B)");
  }
  tuio::SenderConfig config = options.sender;
  config.encoder.objects.max_agents = options.agents;
  if (options.version_flag != 0) config.encoder.version = options.version_flag;
  if (options.blobs_flag) config.encoder.people_as_blobs = true;
  config.encoder.person_radius_m = scene.crowd.tracked_radius;
  config.encoder.agent_radius_m = 0.5f * (scene.crowd.radius_min + scene.crowd.radius_max);
  config.encoder.host.clear();  // each destination's local address
  // TUIO 2.0 frame times: the frame's time (tick × dt) on the wall clock of now.
  config.encoder.unix_origin_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  auto sender = tuio::Sender::start(net::quantization_for(scene), config, std::move(*destinations));
  if (!sender) return sender.error();
  const double dt = scene.sim.dt;
  const double rate = std::clamp(options.frame_rate_hz, 1.0, 1.0 / dt);
  const auto ticks = static_cast<uint32_t>(std::max(1.0, std::round(1.0 / (dt * rate))));
  const bool v2 = config.encoder.version == 2;
  spdlog::info("tuio: sending TUIO {} to {}, {:.0f} frames/s, people as {}, {}", v2 ? "2.0" : "1.1",
               fmt::join(described, ", "), 1.0 / (dt * ticks),
               v2                               ? "/tuio2/ptr + /tuio2/bnd"
               : config.encoder.people_as_blobs ? "/tuio/2Dblb"
                                                : "/tuio/2Dcur",
               options.agents > 0 ? "up to " + std::to_string(options.agents) +
                                        " virtual agents as " + (v2 ? "/tuio2/tok" : "/tuio/2Dobj")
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

void TuioLink::attach_metrics(ops::Registry& r) {
  const auto counter = [&](const char* name, const char* help, const ops::Labels& labels = {}) {
    auto c = r.add_counter(name, help, labels);
    return c ? *c : nullptr;
  };
  const auto gauge = [&](const char* name, const char* help) {
    auto g = r.add_gauge(name, help);
    return g ? *g : nullptr;
  };
  Metrics& m = metrics_;
  m.frames = counter("throng_tuio_frames_total", "TUIO output: frames encoded and sent");
  m.skipped = counter("throng_tuio_frames_skipped_total",
                      "TUIO output: frames replaced by a newer one before they were sent");
  m.datagrams = counter("throng_tuio_datagrams_total",
                        "TUIO output: datagrams sent (TUIO and show events, all destinations)");
  m.bytes = counter("throng_tuio_bytes_total", "TUIO output: bytes sent (UDP payload)");
  const char* errors = "TUIO output: datagrams not sent, by reason";
  m.refused = counter("throng_tuio_send_errors_total", errors, {{"reason", "refused"}});
  m.dropped = counter("throng_tuio_send_errors_total", errors, {{"reason", "dropped"}});
  m.failed = counter("throng_tuio_send_errors_total", errors, {{"reason", "failed"}});
  m.events = counter("throng_tuio_events_total", "Show-control OSC events sent");
  m.events_dropped =
      counter("throng_tuio_events_dropped_total", "Show-control OSC events dropped (queue full)");
  m.sources = gauge("throng_tuio_sources", "TUIO output: sources (the most of any destination)");
  m.largest = gauge("throng_tuio_largest_datagram_bytes", "TUIO output: largest datagram sent");
  update_metrics();
}

void TuioLink::update_metrics() {
  const tuio::SenderCounters c = sender_->counters();
  const auto set = [](ops::Counter* counter, uint64_t v) {
    if (counter != nullptr) counter->set_total(static_cast<double>(v));
  };
  const Metrics& m = metrics_;
  set(m.frames, c.frames);
  set(m.skipped, c.frames_skipped);
  set(m.datagrams, c.datagrams);
  set(m.bytes, c.bytes);
  set(m.refused, c.refused);
  set(m.dropped, c.dropped);
  set(m.failed, c.failed);
  set(m.events, c.events);
  set(m.events_dropped, c.events_dropped);
  if (m.sources != nullptr) m.sources->set(static_cast<double>(c.sources));
  if (m.largest != nullptr) m.largest->set(static_cast<double>(c.largest_datagram));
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
