#include "throng/tuio/sender.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace throng::tuio {

namespace {

using Clock = std::chrono::steady_clock;

sim::Status bad(std::string message) {
  return sim::Status::error(sim::ErrorCode::InvalidArgument, std::move(message));
}

uint64_t ns_since(Clock::time_point start) {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count());
}

void raise_max(std::atomic<uint64_t>& a, uint64_t v) {
  uint64_t old = a.load(std::memory_order_relaxed);
  while (v > old && !a.compare_exchange_weak(old, v, std::memory_order_relaxed)) {
  }
}

class UdpTransport final : public Transport {
public:
  explicit UdpTransport(int fd) : fd_(fd) {}
  ~UdpTransport() override { ::close(fd_); }
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;

  Outcome send(std::span<const uint8_t> datagram) override {
    for (;;) {
      const ssize_t n = ::send(fd_, datagram.data(), datagram.size(), MSG_NOSIGNAL);
      if (n >= 0) return Outcome::Sent;
      switch (errno) {
        case EINTR:
          continue;
        case ECONNREFUSED:  // an ICMP port unreachable for an earlier datagram
          return Outcome::Refused;
        case EAGAIN:
        case ENOBUFS:
          return Outcome::Dropped;
        default:
          return Outcome::Failed;
      }
    }
  }

private:
  int fd_;
};

bool is_loopback(const sockaddr* sa) {
  if (sa->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(sa);
    return (ntohl(in->sin_addr.s_addr) >> 24) == 127;
  }
  if (sa->sa_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(sa);
    if (IN6_IS_ADDR_LOOPBACK(&in6->sin6_addr)) return true;
    return IN6_IS_ADDR_V4MAPPED(&in6->sin6_addr) && in6->sin6_addr.s6_addr[12] == 127;
  }
  return false;
}

// (Appends rather than operator+: GCC 12 sees a false -Wrestrict in the concatenation.)
sim::Status bad_item(std::string_view item, std::string_view why) {
  std::string m = "tuio destination '";
  m.append(item);
  m.append("': ");
  m.append(why);
  return bad(std::move(m));
}

std::string numeric_address(const sockaddr* sa) {
  char text[INET6_ADDRSTRLEN] = {};
  const void* raw =
      sa->sa_family == AF_INET
          ? static_cast<const void*>(&reinterpret_cast<const sockaddr_in*>(sa)->sin_addr)
          : static_cast<const void*>(&reinterpret_cast<const sockaddr_in6*>(sa)->sin6_addr);
  if (::inet_ntop(sa->sa_family, raw, text, sizeof text) == nullptr) return {};
  return text;
}

}  // namespace

std::string Endpoint::text() const {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

sim::Result<std::vector<Endpoint>> parse_endpoints(std::string_view text) {
  std::vector<Endpoint> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view item = text.substr(start, comma - start);
    std::string_view host, port;
    if (!item.empty() && item.front() == '[') {
      const size_t close = item.find(']');
      if (close == std::string_view::npos || close + 1 >= item.size() || item[close + 1] != ':') {
        return bad_item(item, "expected [IPV6]:PORT");
      }
      host = item.substr(1, close - 1);
      port = item.substr(close + 2);
    } else {
      const size_t colon = item.rfind(':');
      if (colon == std::string_view::npos) {
        return bad_item(item, "expected HOST:PORT");
      }
      host = item.substr(0, colon);
      port = item.substr(colon + 1);
      if (host.find(':') != std::string_view::npos) {
        return bad_item(item, "write an IPv6 address as [ADDR]:PORT");
      }
    }
    if (host.empty()) return bad_item(item, "no host");
    unsigned value = 0;
    const bool digits = !port.empty() && port.size() <= 5 &&
                        port.find_first_not_of("0123456789") == std::string_view::npos;
    if (digits) {
      for (const char c : port) value = value * 10 + static_cast<unsigned>(c - '0');
    }
    if (!digits || value < 1 || value > 65535) {
      return bad_item(item, "the port must be 1 … 65535");
    }
    out.push_back(Endpoint{std::string(host), static_cast<uint16_t>(value)});
    start = comma + 1;
  }
  return out;
}

sim::Result<UdpDestination> open_udp(const Endpoint& endpoint) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(endpoint.port);
  if (const int rc = ::getaddrinfo(endpoint.host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    return bad("tuio destination " + endpoint.text() + ": " + ::gai_strerror(rc));
  }
  std::string why = "no address";
  for (const addrinfo* ai = found; ai != nullptr; ai = ai->ai_next) {
    const int fd = ::socket(ai->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
      why = std::strerror(errno);
      continue;
    }
    // A show network may well be a broadcast address (10.0.0.255): allowed, before connect().
    const int on = 1;
    if (ai->ai_family == AF_INET) ::setsockopt(fd, SOL_SOCKET, SO_BROADCAST, &on, sizeof on);
    if (::connect(fd, ai->ai_addr, ai->ai_addrlen) != 0) {
      why = std::strerror(errno);
      ::close(fd);
      continue;
    }
    UdpDestination d;
    d.transport = std::make_unique<UdpTransport>(fd);
    d.loopback = is_loopback(ai->ai_addr);
    d.address = numeric_address(ai->ai_addr);
    sockaddr_storage local{};
    socklen_t local_length = sizeof local;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &local_length) == 0) {
      d.local_address = numeric_address(reinterpret_cast<const sockaddr*>(&local));
    }
    ::freeaddrinfo(found);
    return d;
  }
  ::freeaddrinfo(found);
  return bad("tuio destination " + endpoint.text() + ": " + why);
}

sim::Result<std::vector<Destination>> open_destinations(const std::vector<Endpoint>& endpoints,
                                                        size_t max_datagram_bytes) {
  std::vector<Destination> out;
  for (const Endpoint& e : endpoints) {
    auto udp = open_udp(e);
    if (!udp) return udp.error();
    Destination d;
    d.name = e.text();
    d.transport = std::move(udp->transport);
    d.local_address = udp->local_address;
    d.max_datagram_bytes = max_datagram_bytes != 0 ? max_datagram_bytes
                           : udp->loopback         ? kLoopbackDatagramBytes
                                                   : kNetworkDatagramBytes;
    out.push_back(std::move(d));
  }
  return out;
}

sim::Result<std::unique_ptr<Sender>> Sender::start(const protocol::Quantization& q,
                                                   SenderConfig config,
                                                   std::vector<Destination> destinations) {
  if (destinations.empty()) return bad("tuio: no destination");
  if (!(config.pacing.window_s >= 0.0) || config.pacing.window_s > 1.0 ||
      config.pacing.burst_bytes == 0) {
    return bad("tuio: pacing window must be 0 … 1 s and the burst at least one byte");
  }
  std::vector<Dest> dests;
  for (Destination& d : destinations) {
    if (!d.transport) return bad("tuio destination " + d.name + ": no transport");
    EncoderConfig ec = config.encoder;
    ec.max_datagram_bytes = d.max_datagram_bytes;
    if (ec.host.empty()) ec.host = d.local_address.empty() ? "localhost" : d.local_address;
    if (auto st = validate(ec); !st.ok()) return st;
    dests.push_back(Dest{d.name, std::move(d.transport), Encoder(q, std::move(ec))});
  }
  std::unique_ptr<Sender> s(new Sender(std::move(dests), config.pacing, config.max_pending_events));
  s->thread_ = std::thread([p = s.get()] { p->run(); });
  return s;
}

Sender::Sender(std::vector<Dest> dests, Pacing pacing, size_t max_events)
    : dests_(std::move(dests)), pacing_(pacing), max_events_(max_events) {
  for (const Dest& d : dests_) names_.push_back(d.name);
}

Sender::~Sender() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Sender::submit(protocol::ViewPtr view, double time_s) {
  if (!view) return;
  {
    std::lock_guard lock(mutex_);
    if (frame_) c_.frames_skipped.fetch_add(1, std::memory_order_relaxed);
    frame_ = std::move(view);
    frame_time_s_ = time_s;
  }
  wake_.notify_one();
}

void Sender::submit(std::vector<ShowEvent> events) {
  if (events.empty()) return;
  {
    std::lock_guard lock(mutex_);
    for (ShowEvent& e : events) {
      if (events_.size() >= max_events_) {
        c_.events_dropped.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      events_.push_back(std::move(e));
    }
  }
  wake_.notify_one();
}

bool Sender::wait_idle(double timeout_s) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return !busy_ && !frame_ && events_.empty(); });
}

SenderCounters Sender::counters() const {
  const auto get = [](const std::atomic<uint64_t>& a) { return a.load(std::memory_order_relaxed); };
  SenderCounters s;
  s.frames = get(c_.frames);
  s.frames_skipped = get(c_.frames_skipped);
  s.datagrams = get(c_.datagrams);
  s.bytes = get(c_.bytes);
  s.refused = get(c_.refused);
  s.dropped = get(c_.dropped);
  s.failed = get(c_.failed);
  s.events = get(c_.events);
  s.events_dropped = get(c_.events_dropped);
  s.largest_datagram = get(c_.largest);
  s.sources = get(c_.sources);
  s.encode_seconds = static_cast<double>(get(c_.encode_ns)) * 1e-9;
  s.send_seconds = static_cast<double>(get(c_.send_ns)) * 1e-9;
  s.last_frame_seconds = static_cast<double>(get(c_.last_frame_ns)) * 1e-9;
  return s;
}

void Sender::run() {
  std::vector<ShowEvent> events;
  for (;;) {
    protocol::ViewPtr frame;
    double time_s = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || frame_ || !events_.empty(); });
      if (!frame_ && events_.empty()) break;  // stopping, nothing left
      frame = std::move(frame_);
      frame_.reset();
      time_s = frame_time_s_;
      events.swap(events_);
      busy_ = true;
    }
    uint64_t frame_ns = 0;
    for (Dest& d : dests_) {
      for (const ShowEvent& e : events) {
        send_one(d, encode_event(e, d.encoder));
        c_.events.fetch_add(1, std::memory_order_relaxed);
      }
      if (frame) frame_ns += send_frame(d, *frame, time_s);
    }
    events.clear();
    if (frame) {
      c_.last_frame_ns.store(frame_ns, std::memory_order_relaxed);
      c_.frames.fetch_add(1, std::memory_order_relaxed);
    }
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
    }
    idle_.notify_all();
  }
  {
    std::lock_guard lock(mutex_);
    busy_ = false;
  }
  idle_.notify_all();
}

Transport::Outcome Sender::send_one(Dest& d, std::span<const uint8_t> bytes) {
  const Clock::time_point start = Clock::now();
  const Transport::Outcome o = d.transport->send(bytes);
  c_.send_ns.fetch_add(ns_since(start), std::memory_order_relaxed);
  switch (o) {
    case Transport::Outcome::Sent:
      c_.datagrams.fetch_add(1, std::memory_order_relaxed);
      c_.bytes.fetch_add(bytes.size(), std::memory_order_relaxed);
      raise_max(c_.largest, bytes.size());
      break;
    case Transport::Outcome::Refused:
      c_.refused.fetch_add(1, std::memory_order_relaxed);
      break;
    case Transport::Outcome::Dropped:
      c_.dropped.fetch_add(1, std::memory_order_relaxed);
      break;
    case Transport::Outcome::Failed:
      c_.failed.fetch_add(1, std::memory_order_relaxed);
      break;
  }
  return o;
}

uint64_t Sender::send_frame(Dest& d, const protocol::View& view, double time_s) {
  const Clock::time_point start = Clock::now();
  scratch_.clear();
  const FrameStats stats = d.encoder.encode(view, time_s, scratch_);
  const uint64_t encode_ns = ns_since(start);
  c_.encode_ns.fetch_add(encode_ns, std::memory_order_relaxed);
  raise_max(c_.sources, d.encoder.source_count());
  const size_t bursts = (stats.bytes + pacing_.burst_bytes - 1) / pacing_.burst_bytes;
  const auto pause =
      bursts > 1 ? std::chrono::duration<double>(pacing_.window_s / static_cast<double>(bursts - 1))
                 : std::chrono::duration<double>(0);
  uint64_t busy_ns = encode_ns;
  size_t in_burst = 0;
  for (size_t i = 0; i < scratch_.size(); ++i) {
    const std::vector<uint8_t>& bytes = scratch_[i];
    if (in_burst > 0 && in_burst + bytes.size() > pacing_.burst_bytes && pause.count() > 0) {
      bool stopping = false;
      {
        std::lock_guard lock(mutex_);
        stopping = stop_;
      }
      if (!stopping) std::this_thread::sleep_for(pause);
      in_burst = 0;
    }
    const Clock::time_point sent = Clock::now();
    if (send_one(d, bytes) != Transport::Outcome::Sent) d.encoder.resend(i);
    busy_ns += ns_since(sent);
    in_burst += bytes.size();
  }
  return busy_ns;
}

}  // namespace throng::tuio
