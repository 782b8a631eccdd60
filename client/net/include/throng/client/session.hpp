#pragma once
// Client side of the protocol (protocol/SPEC.md): connects over TCP (Hello → Welcome), then
// UDP with the connect token (ConnectRequest → Challenge → ChallengeResponse), receives and
// decodes snapshot parts against the baselines it holds, acks complete snapshots, and keeps an
// interpolated world for rendering. Reconnects with exponential backoff when the server goes
// away or restarts.
//
// Threading: a Session lives on the io_context it is given; run that context on one thread.
// Methods marked [any thread] take an internal lock and may be called from a render thread.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "throng/client/interpolation.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::client {

struct ClientConfig {
  std::string host = "127.0.0.1";
  uint16_t port = 7777;
  protocol::Role role = protocol::Role::Spectator;
  std::string name = "client";
  std::string credentials;  // operators only
  // false: parse only packet and part headers, ack complete snapshots by sequence number and
  // keep no world (load-test bots); true: decode every agent and keep baselines.
  bool decode = true;
  double interpolation_delay_s = 0.1;
  double max_extrapolation_s = 0.2;
  bool reconnect = true;
  double reconnect_min_s = 0.25;
  double reconnect_max_s = 5.0;
  std::optional<protocol::Viewport> viewport;
  // Added: send UDP here instead of Welcome.udp_port (tests put a lossy relay in between).
  std::optional<uint16_t> udp_port_override;
  uint64_t seed = 0;  // reconnect jitter; 0: from std::random_device
  // false: decode and keep baselines but feed no Interpolator (sample() stays empty); for
  // clients that verify the stream rather than draw it.
  bool interpolate = true;
};

enum class ConnectionState : uint8_t {
  Idle,
  Connecting,   // TCP connect + Hello sent
  Handshaking,  // Welcome received, UDP handshake under way
  Streaming,    // snapshots arriving
  Backoff,      // waiting to reconnect
  Rejected,     // the server said no (reason()); no reconnect
  Stopped,
};

struct ClientStats {
  uint64_t datagrams = 0, bytes = 0;  // UDP received
  uint64_t parts = 0;                 // snapshot parts accepted
  uint64_t snapshots = 0;             // complete snapshots (acked)
  uint64_t snapshots_missed = 0;      // sequence gaps never completed
  uint64_t decoded_agents = 0;        // agents decoded (decode mode)
  uint64_t full_snapshots = 0;        // received without a baseline
  uint64_t reconnects = 0;
  std::array<uint64_t, protocol::kDropCount> drops{};
  std::vector<float> age_ms;  // per complete snapshot: receive − tick time
  double rtt_ms = 0;
  // Added.
  uint64_t snapshots_expected = 0;  // sequence numbers the server sent (loss = missed / this)
  uint64_t connects = 0;            // times streaming began (first snapshot of a connection)
  uint64_t duplicates = 0;          // parts received twice, or of snapshots already complete
  uint64_t late_parts = 0;          // parts too old to use (reordered past newer baselines)
  uint64_t decode_errors = 0;       // parts/snapshots that failed to decode (decode mode)
  uint64_t verify_failures = 0;     // complete views breaking the protocol's invariants
  uint64_t snapshot_bytes = 0;      // datagram bytes of the parts of complete snapshots
  uint64_t snapshot_agents = 0;     // agents in complete decoded snapshots
};

class Session {
public:
  Session(boost::asio::io_context& io, ClientConfig config);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Both post to the io_context, so they may be called from any thread; the Session must be
  // destroyed before its io_context (the destructor stops it and posts the teardown).
  void start();
  void stop();  // Bye + Disconnect, no reconnect

  [[nodiscard]] ConnectionState state() const;            // [any thread]
  [[nodiscard]] std::string reason() const;               // Reject / Bye text [any thread]
  void set_input(const protocol::ClientInput& input);     // players [any thread]
  void set_viewport(const protocol::Viewport& viewport);  // [any thread]
  void send_operator_command(const protocol::OperatorCommand& command);  // [any thread]

  [[nodiscard]] std::optional<protocol::Welcome> welcome() const;  // [any thread]
  [[nodiscard]] uint32_t leader_id() const;                        // kNoAgent until assigned
  [[nodiscard]] ClientStats stats() const;                         // [any thread] (copy)
  void take_age_samples(std::vector<float>& out);                  // moves age_ms out
  [[nodiscard]] std::optional<protocol::ServerStats> server_stats() const;  // [any thread]
  // Newest complete decoded snapshot (decode mode), or null. [any thread] (shared copy)
  [[nodiscard]] protocol::ViewPtr latest_view() const;
  // The world at `now` minus the interpolation delay. [any thread]
  void sample(double now_s, std::vector<RenderAgent>& out) const;
  // Added: the clock sample() expects (steady_clock, seconds).
  [[nodiscard]] static double clock_s();

  std::function<void(const protocol::Event&)> on_event;                     // io thread
  std::function<void(const protocol::OperatorResult&)> on_operator_result;  // io thread

private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace throng::client
