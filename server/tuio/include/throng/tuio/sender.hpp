#pragma once
// Putting TUIO on the wire: destinations, their UDP sockets, and a sender thread that encodes
// and paces each frame (docs/tuio.md). The simulation thread only hands over a frame (a
// shared, immutable protocol::View: a pointer swap under a short lock) and the tick's show
// events; everything else happens on the sender's thread.
//
//   tick thread ── submit(view, t) ──▶ [one slot: the newest frame wins] ──▶ sender thread
//               ── submit(events)  ──▶ [queue, bounded]                    │ per destination:
//                                                                          │  events, then the
//                                                                          ▼  frame's datagrams,
//                                                         Encoder ─▶ bytes ─▶ Transport (paced)
//
// A frame that arrives while the previous one is still being sent replaces any frame waiting
// behind it (counted as skipped): receivers want the newest state, not a backlog. Events are
// never replaced (only dropped, and counted, past max_pending_events).
//
// A receiver that is down is not an error: its host answers with ICMP port unreachable, the
// connected socket reports ECONNREFUSED on a later send, and that is counted ("refused") like
// every other failed send. Nothing here throws, logs or stops the server.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "throng/protocol/snapshot.hpp"
#include "throng/sim/status.hpp"
#include "throng/tuio/encoder.hpp"

namespace throng::tuio {

inline constexpr uint16_t kDefaultPort = 3333;
inline constexpr size_t kLoopbackDatagramBytes = 4000;  // the reference C++ client's limit
inline constexpr size_t kNetworkDatagramBytes = 1400;   // an Ethernet MTU, with room to spare

struct Endpoint {
  std::string host;  // name or numeric address (IPv6 without brackets)
  uint16_t port = kDefaultPort;
  [[nodiscard]] std::string text() const;  // "host:port", "[v6]:port"
};

// "HOST:PORT[,HOST:PORT…]"; "[::1]:3333" for IPv6; the port is required, 1 … 65535.
sim::Result<std::vector<Endpoint>> parse_endpoints(std::string_view text);

// One destination's socket.
class Transport {
public:
  enum class Outcome : uint8_t { Sent, Refused, Dropped, Failed };
  virtual ~Transport() = default;
  virtual Outcome send(std::span<const uint8_t> datagram) = 0;
};

// A non-blocking UDP socket connected to the endpoint (resolved once, here). Connected, so
// that an ICMP port unreachable comes back as ECONNREFUSED (Refused); a full send buffer is
// Dropped. `loopback` says whether the address is 127.0.0.0/8 or ::1.
struct UdpDestination {
  std::unique_ptr<Transport> transport;
  bool loopback = false;
  std::string address;        // the destination's, numeric, as resolved
  std::string local_address;  // ours, as the destination sees it (source names' "@address")
};
sim::Result<UdpDestination> open_udp(const Endpoint& endpoint);

// Spreading a frame's datagrams: after every burst_bytes, a pause of window_s / (bursts - 1),
// so a large frame takes about window_s and a receiver's socket buffer (Linux: 208 KiB by
// default) never gets more than burst_bytes at once. A frame within one burst is not paced.
struct Pacing {
  double window_s = 0.010;
  size_t burst_bytes = 32 * 1024;
};

struct SenderConfig {
  // max_datagram_bytes is set per destination (Destination); an empty host becomes each
  // destination's local_address.
  EncoderConfig encoder;
  Pacing pacing;
  size_t max_pending_events = 1024;
};

struct Destination {
  std::string name;  // for people: "127.0.0.1:3333"
  std::unique_ptr<Transport> transport;
  size_t max_datagram_bytes = kLoopbackDatagramBytes;
  std::string local_address;  // for source names when the config has no host
};

// Opens every endpoint; the datagram limit is 4,000 bytes for loopback addresses, 1,400
// otherwise, unless `max_datagram_bytes` (non-zero) says otherwise for all of them.
sim::Result<std::vector<Destination>> open_destinations(const std::vector<Endpoint>& endpoints,
                                                        size_t max_datagram_bytes = 0);

struct SenderCounters {
  uint64_t frames = 0;          // frames encoded and sent
  uint64_t frames_skipped = 0;  // replaced by a newer one before the sender got to them
  uint64_t datagrams = 0;       // sent, all destinations, TUIO and events
  uint64_t bytes = 0;
  uint64_t refused = 0;  // ECONNREFUSED: nobody listening there
  uint64_t dropped = 0;  // socket buffer full
  uint64_t failed = 0;   // any other send error
  uint64_t events = 0;   // show events sent (per destination)
  uint64_t events_dropped = 0;
  uint64_t largest_datagram = 0;
  uint64_t sources = 0;           // the most any destination's encoder has
  double encode_seconds = 0;      // wall time spent encoding, all frames
  double send_seconds = 0;        // in send calls (pauses not counted)
  double last_frame_seconds = 0;  // encode + send of the last frame, all destinations
};

class Sender {
public:
  // Starts the thread. The config is validated (per destination, with its datagram limit).
  static sim::Result<std::unique_ptr<Sender>> start(const protocol::Quantization& q,
                                                    SenderConfig config,
                                                    std::vector<Destination> destinations);
  ~Sender();  // sends what is pending, then joins the thread
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  // ---- Any thread (the simulation's) ----
  // A frame at time_s (seconds on one clock, non-decreasing). Newest wins.
  void submit(protocol::ViewPtr view, double time_s);
  void submit(std::vector<ShowEvent> events);
  [[nodiscard]] SenderCounters counters() const;
  // Blocks until nothing is pending or being sent, or the timeout passes (tests, shutdown).
  bool wait_idle(double timeout_s);
  [[nodiscard]] const std::vector<std::string>& destination_names() const { return names_; }

private:
  struct Dest {
    std::string name;
    std::unique_ptr<Transport> transport;
    Encoder encoder;
  };
  Sender(std::vector<Dest> dests, Pacing pacing, size_t max_events);
  void run();
  // Encodes and sends one frame to one destination; returns the ns spent (pauses not counted).
  uint64_t send_frame(Dest& d, const protocol::View& view, double time_s);
  Transport::Outcome send_one(Dest& d, std::span<const uint8_t> bytes);

  std::vector<Dest> dests_;
  std::vector<std::string> names_;
  Pacing pacing_;
  size_t max_events_;

  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  protocol::ViewPtr frame_;  // guarded by mutex_
  double frame_time_s_ = 0;
  std::vector<ShowEvent> events_;
  bool busy_ = false;
  bool stop_ = false;

  struct Atomics {
    std::atomic<uint64_t> frames{0}, frames_skipped{0}, datagrams{0}, bytes{0}, refused{0},
        dropped{0}, failed{0}, events{0}, events_dropped{0}, largest{0}, sources{0};
    std::atomic<uint64_t> encode_ns{0}, send_ns{0}, last_frame_ns{0};
  };
  Atomics c_;
  std::vector<std::vector<uint8_t>> scratch_;  // sender thread only
  std::thread thread_;                         // last: started when everything else exists
};

}  // namespace throng::tuio
