#include "tuio_input.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <numbers>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

namespace throng::app {

namespace {

sim::Status bad(std::string message) {
  return sim::Status::error(sim::ErrorCode::InvalidArgument, std::move(message));
}

// "[HOST:]PORT", "[V6]:PORT"; PORT 0 … 65535.
sim::Status split_listen(const std::string& text, std::string& host, std::string& port) {
  host = "127.0.0.1";
  if (!text.empty() && text.front() == '[') {
    const size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      return bad(fmt::format("--tuio-in '{}': expected [IPV6]:PORT", text));
    }
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else if (const size_t colon = text.rfind(':'); colon != std::string::npos) {
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  } else {
    port = text;
  }
  const bool digits = !port.empty() && port.size() <= 5 &&
                      port.find_first_not_of("0123456789") == std::string::npos &&
                      std::stoul(port) <= 65535;
  if (host.empty() || !digits)
    return bad(fmt::format("--tuio-in '{}': expected [HOST:]PORT", text));
  return sim::Status::success();
}

std::string sender_text(const sockaddr_storage& from) {
  char host[INET6_ADDRSTRLEN] = {};
  uint16_t port = 0;
  if (from.ss_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(&from);
    ::inet_ntop(AF_INET, &in->sin_addr, host, sizeof host);
    port = ntohs(in->sin_port);
    return fmt::format("{}:{}", host, port);
  }
  const auto* in6 = reinterpret_cast<const sockaddr_in6*>(&from);
  ::inet_ntop(AF_INET6, &in6->sin6_addr, host, sizeof host);
  port = ntohs(in6->sin6_port);
  return fmt::format("[{}]:{}", host, port);
}

}  // namespace

sim::Result<tuio::FloorTransform> floor_transform(const sim::SceneDesc& scene,
                                                  const TuioInputOptions& o) {
  if (o.homography) return tuio::FloorTransform::homography(*o.homography);
  const auto& b = scene.bounds;
  const std::array<double, 2> origin = o.origin.value_or(std::array<double, 2>{b.min.x, b.min.y});
  const std::array<double, 2> size =
      o.size.value_or(std::array<double, 2>{b.max.x - b.min.x, b.max.y - b.min.y});
  if (!(std::isfinite(size[0]) && std::isfinite(size[1]) && size[0] != 0 && size[1] != 0)) {
    return bad("tuio input: the floor rectangle needs a finite, non-zero size");
  }
  return tuio::FloorTransform::rectangle(origin[0], origin[1], size[0], size[1],
                                         o.rotation_deg * std::numbers::pi / 180.0, o.flip_y);
}

sim::Result<std::unique_ptr<TuioInput>> TuioInput::start(const sim::SceneDesc& scene,
                                                         const TuioInputOptions& options) {
  if (!options.enabled()) return std::unique_ptr<TuioInput>();
  auto transform = floor_transform(scene, options);
  if (!transform) return transform.error();
  std::string host, port;
  if (auto st = split_listen(options.listen, host, port); !st.ok()) return st;
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    return bad(fmt::format("--tuio-in {}: {}", options.listen, ::gai_strerror(rc)));
  }
  std::string why = "no address";
  int fd = -1;
  for (const addrinfo* ai = found; ai != nullptr && fd < 0; ai = ai->ai_next) {
    fd = ::socket(ai->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
      why = std::strerror(errno);
      continue;
    }
    if (::bind(fd, ai->ai_addr, ai->ai_addrlen) != 0) {
      why = std::strerror(errno);
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(found);
  if (fd < 0) return bad(fmt::format("--tuio-in {}: {}", options.listen, why));
  // A tracker sends a bundle per frame per source; a few hundred KiB absorb a stall of the
  // reader (the kernel caps it at net.core.rmem_max).
  const int buffer = 1 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  sockaddr_storage bound{};
  socklen_t length = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &length);
  const uint16_t bound_port =
      ntohs(bound.ss_family == AF_INET ? reinterpret_cast<sockaddr_in*>(&bound)->sin_port
                                       : reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port);
  tuio::InputConfig config;
  config.transform = *transform;
  config.max_sources = options.max_sources;
  config.max_cursors = options.max_cursors;
  const auto& h = transform->matrix();
  spdlog::info(
      "tuio-in: listening on {}:{} (udp), /tuio/2Dcur from any tracker; floor (x, y, w) = "
      "[{:g} {:g} {:g}; {:g} {:g} {:g}; {:g} {:g} {:g}] · (u, v, 1)",
      bound.ss_family == AF_INET6 ? fmt::format("[{}]", host) : host, bound_port, h[0], h[1], h[2],
      h[3], h[4], h[5], h[6], h[7], h[8]);
  return std::unique_ptr<TuioInput>(new TuioInput(fd, bound_port, std::move(config)));
}

TuioInput::TuioInput(int fd, uint16_t port, tuio::InputConfig config)
    : fd_(fd), port_(port), start_(std::chrono::steady_clock::now()), decoder_(std::move(config)) {
  publish();
  reader_ = std::thread([this] { run(); });
}

void TuioInput::publish() {
  auto next = std::make_shared<Snapshot>();
  next->sources = decoder_.sources();
  next->counters = decoder_.counters();
  next->cursors = decoder_.cursor_count();
  std::shared_ptr<const Snapshot> old;  // freed outside the lock
  const std::lock_guard lock(mutex_);
  old = std::exchange(published_, std::move(next));
}

std::shared_ptr<const TuioInput::Snapshot> TuioInput::snapshot() const {
  const std::lock_guard lock(mutex_);
  return published_;
}

TuioInput::~TuioInput() {
  stop_ = true;
  if (reader_.joinable()) reader_.join();
  ::close(fd_);
}

double TuioInput::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void TuioInput::run() {
  std::vector<uint8_t> buffer(65536);
  double last_forget_s = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, 50);  // also how soon a stop is seen
    if (ready < 0 && errno != EINTR) receive_errors_.fetch_add(1, std::memory_order_relaxed);
    // Drain what is there (bounded, so that a flood still lets a stop through).
    bool changed = false;
    for (int k = 0; ready > 0 && k < 256; ++k) {
      sockaddr_storage from{};
      socklen_t from_length = sizeof from;
      const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                                   reinterpret_cast<sockaddr*>(&from), &from_length);
      if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
          receive_errors_.fetch_add(1, std::memory_order_relaxed);
        }
        break;
      }
      // A datagram longer than the buffer came truncated: refuse it (an empty one is malformed).
      const auto size = static_cast<size_t>(n) <= buffer.size() ? static_cast<size_t>(n) : 0;
      (void)decoder_.receive(sender_text(from), std::span(buffer.data(), size), now_s());
      changed = true;
    }
    if (const double now = now_s(); now - last_forget_s >= 1.0) {
      last_forget_s = now;
      decoder_.forget_older_than(now, kForgetAfterS);
      changed = true;
    }
    if (changed) publish();
  }
}

void TuioInput::collect(fusion::TickTracks& out) {
  const double now = now_s();
  const std::shared_ptr<const Snapshot> snap = snapshot();
  for (const auto& [name, source] : snap->sources) {
    fusion::TrackSet set;
    set.camera = name;
    set.sequence = source.sequence;
    set.age_s = std::max(0.0, now - source.received_s);
    set.tracks.reserve(source.cursors.size());
    for (const tuio::FloorCursor& c : source.cursors) {
      set.tracks.push_back(
          fusion::TrackObs{c.id, fusion::TrackState::Confirmed, c.x, c.y, c.vx, c.vy});
    }
    out.cameras.push_back(std::move(set));
  }
}

tuio::InputCounters TuioInput::counters() const {
  return snapshot()->counters;
}

size_t TuioInput::source_count() const {
  return snapshot()->sources.size();
}

TuioInput::Figures TuioInput::figures() const {
  const std::shared_ptr<const Snapshot> snap = snapshot();
  return {snap->counters, snap->sources.size(), snap->cursors};
}

std::string TuioInput::summary() const {
  const auto [c, sources, cursors] = figures();
  uint64_t dropped = 0;
  std::string reasons;
  for (size_t k = 0; k < tuio::kInputDropCount; ++k) {
    if (c.drops[k] == 0) continue;
    dropped += c.drops[k];
    reasons += fmt::format("{}{} {}", reasons.empty() ? "" : ", ",
                           tuio::input_drop_name(static_cast<tuio::InputDrop>(k)), c.drops[k]);
  }
  return fmt::format(
      "datagrams {}, bundles {}, dropped {}{}, sources {}, cursors {}{}", c.datagrams, c.bundles,
      dropped, reasons.empty() ? "" : " (" + reasons + ")", sources, cursors,
      receive_errors() > 0 ? fmt::format(", receive errors {}", receive_errors()) : std::string());
}

void TuioInput::attach_metrics(ops::Registry& r) {
  Metrics m;
  const auto counter = [&](const char* name, const char* help, const ops::Labels& labels = {}) {
    auto c = r.add_counter(name, help, labels);
    return c ? *c : nullptr;
  };
  m.datagrams = counter("throng_tuio_in_datagrams_total", "TUIO input: datagrams received");
  m.bundles = counter("throng_tuio_in_bundles_total", "TUIO input: /tuio/2Dcur bundles accepted");
  for (size_t k = 0; k < tuio::kInputDropCount; ++k) {
    m.drops[k] = counter("throng_tuio_in_drops_total", "TUIO input: datagrams dropped, by reason",
                         {{"reason", tuio::input_drop_name(static_cast<tuio::InputDrop>(k))}});
  }
  m.errors = counter("throng_tuio_in_receive_errors_total", "TUIO input: socket receive errors");
  if (auto g = r.add_gauge("throng_tuio_in_sources", "TUIO input: trackers' sources known")) {
    m.sources = *g;
  }
  if (auto g = r.add_gauge("throng_tuio_in_cursors", "TUIO input: cursors on the floor now")) {
    m.cursors = *g;
  }
  metrics_ = m;
  update_metrics();
}

void TuioInput::update_metrics() {
  if (!metrics_) return;
  const auto [c, sources, cursors] = figures();
  const Metrics& m = *metrics_;
  const auto set = [](ops::Counter* counter, uint64_t v) {
    if (counter != nullptr) counter->set_total(static_cast<double>(v));
  };
  set(m.datagrams, c.datagrams);
  set(m.bundles, c.bundles);
  for (size_t k = 0; k < tuio::kInputDropCount; ++k) set(m.drops[k], c.drops[k]);
  set(m.errors, receive_errors());
  if (m.sources != nullptr) m.sources->set(static_cast<double>(sources));
  if (m.cursors != nullptr) m.cursors->set(static_cast<double>(cursors));
}

}  // namespace throng::app
