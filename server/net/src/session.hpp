#pragma once
// One client's state on the network thread, from its Welcome to the end of its control
// connection (TCP, or a WebSocket whose session streams from its Welcome on): credentials, the UDP
// handshake, the replay window, the ring of snapshots sent (baselines), interest accumulators and
// the bandwidth budget.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/ip/udp.hpp>

#include "clock.hpp"
#include "interest.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/crypto.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/sequence.hpp"
#include "throng/protocol/snapshot.hpp"
#include "token_bucket.hpp"

namespace throng::net::detail {

class Connection;
class WsConnection;

enum class Transport : uint8_t {
  Udp,        // snapshots over UDP after the handshake (SPEC.md §4)
  WebSocket,  // snapshots on the control connection itself (SPEC.md §11): no handshake
};

enum class UdpState : uint8_t {
  AwaitingConnect,  // Welcome sent; no valid ConnectRequest yet
  Challenged,       // Challenge sent to pending_endpoint; waiting for its echo
  Streaming,        // address proven: snapshots flow to `endpoint`
};

// A snapshot as sent: the client may acknowledge it, and then it can serve as a baseline.
struct SentSnapshot {
  uint16_t seq = 0;
  uint32_t tick = 0;
  protocol::ViewPtr view;  // exactly what the client decodes (EncodedSnapshot::view)
  bool shared = false;     // coded from the frame's shared view, so other clients may share it
  Clock::time_point sent{};
  bool acked = false;
  bool full = false;  // sent without a baseline
};

struct Session {
  uint32_t id = 0;
  protocol::Role role = protocol::Role::Spectator;
  std::string name;
  std::weak_ptr<Connection> connection;
  Transport transport = Transport::Udp;
  std::weak_ptr<WsConnection> ws;  // WebSocket: the same connection, for snapshots
  protocol::SessionKey key{};
  Clock::time_point welcomed{};

  UdpState state = UdpState::AwaitingConnect;
  protocol::Cookie cookie{};
  boost::asio::ip::udp::endpoint pending_endpoint;  // where the Challenge went
  boost::asio::ip::udp::endpoint endpoint;          // proven address (Streaming)
  Clock::time_point last_challenge{};
  bool challenged_once = false;
  Clock::time_point last_udp{};  // last datagram that passed every check
  protocol::ReplayWindow replay;
  uint64_t next_packet = 1;  // server → client packet numbers

  uint16_t next_seq = 0;
  std::deque<SentSnapshot> ring;  // oldest first, at most config.baseline_window
  protocol::RttEstimator rtt;
  std::optional<protocol::Viewport> viewport;
  uint32_t leader = protocol::kNoAgent;
  std::vector<std::string> cameras;      // vision: the camera names its TrackSets gave, in order
  std::vector<std::string> bad_cameras;  // vision: names that break the rule, each counted once
  Interest interest;
  TokenBucket bucket;
  // Recent coded bits per fresh agent of its own views (0: no sample yet).
  double bits_per_fresh = 0;

  [[nodiscard]] const SentSnapshot* newest_acked() const {
    for (auto it = ring.rbegin(); it != ring.rend(); ++it) {
      if (it->acked) return &*it;
    }
    return nullptr;
  }
};

}  // namespace throng::net::detail
