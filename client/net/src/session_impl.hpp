#pragma once
// The io-thread side of a Session. One Connection per attempt (TCP + UDP + timers); every
// asynchronous handler holds the Impl and its Connection, and does nothing once that
// Connection is closed or replaced, so a late completion from an old attempt can never touch a
// new one. State read by other threads (state, stats, views, the interpolator) sits under `mu`;
// everything else is touched only on the io thread.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "snapshot_receiver.hpp"
#include "throng/client/interpolation.hpp"
#include "throng/client/session.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/sequence.hpp"

namespace throng::client::detail {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

// Handshake and streaming timings (the brief of issue 3; SPEC.md §4).
inline constexpr auto kHandshakeResend = std::chrono::milliseconds(250);
inline constexpr auto kKeepalive = std::chrono::milliseconds(100);
inline constexpr auto kSilenceTimeout = std::chrono::seconds(3);  // no snapshot: reconnect
// Connecting to the first snapshot. As long as the server's own handshake timeout (10 s by
// default): a busy server may take seconds to get to a new client, and giving up sooner only
// adds the load of another attempt (a new Welcome, a new full snapshot) to the load that
// made it slow.
inline constexpr auto kHandshakeTimeout = std::chrono::seconds(10);
inline constexpr size_t kMaxAgeSamples = size_t{1} << 20;  // per Session, until taken
inline constexpr int kMaxDatagramsPerWake = 64;            // fairness between sessions

enum class UdpPhase : uint8_t { None, Requesting, Responding, Streaming };

struct Connection {
  explicit Connection(asio::io_context& io) : resolver(io), tcp(io), udp(io), timer(io) {}

  asio::ip::tcp::resolver resolver;
  asio::ip::tcp::socket tcp;
  asio::ip::udp::socket udp;
  asio::steady_timer timer;
  bool closed = false;
  bool tcp_connected = false;

  protocol::FrameParser parser;
  std::array<uint8_t, 16 * 1024> tcp_buf{};
  std::deque<std::vector<uint8_t>> writes;  // frames; the front one is being written
  bool writing = false;

  bool welcomed = false;
  protocol::Welcome welcome;
  protocol::Quantization q;
  UdpPhase phase = UdpPhase::None;
  protocol::Cookie cookie{};
  uint64_t next_packet = 1;  // never reused within a session: the server's replay window
  std::optional<SnapshotReceiver> receiver;
  SnapshotReceiver::PartSink sink;  // into the Interpolator; empty when not interpolating
  double arrival_s = 0;             // local clock of the datagram being handled
  // One byte more than the protocol allows, so an oversized datagram is seen, not truncated.
  std::array<uint8_t, protocol::kMaxDatagramBytes + 1> udp_buf{};

  Clock::time_point started, last_snapshot, last_update, last_handshake;
  // Send times of our recent packets by number, for RTT from the server's ack_packet echo.
  std::array<std::pair<uint64_t, Clock::time_point>, 256> sent{};
  uint64_t last_ack_packet = 0;
};

}  // namespace throng::client::detail

namespace throng::client {

struct Session::Impl : std::enable_shared_from_this<Session::Impl> {
  using Connection = detail::Connection;
  using Clock = detail::Clock;

  Impl(boost::asio::io_context& io_context, ClientConfig cfg);

  boost::asio::io_context& io;
  const ClientConfig config;

  // ---- [any thread], under mu ----
  mutable std::mutex mu;
  ConnectionState state = ConnectionState::Idle;
  std::string reason;
  std::optional<protocol::ClientInput> input;
  std::optional<protocol::Viewport> viewport;
  std::optional<protocol::Welcome> welcome;
  uint32_t leader = protocol::kNoAgent;
  ClientStats stats;
  std::optional<protocol::ServerStats> server_stats;
  protocol::ViewPtr latest;
  std::optional<Interpolator> interp;

  // The owning Session's callbacks; null once the Session is gone.
  std::mutex owner_mu;
  Session* owner = nullptr;

  std::atomic<bool> stop_requested{false};

  // ---- io thread only ----
  std::shared_ptr<Connection> conn;
  boost::asio::steady_timer backoff_timer;
  unsigned failures = 0;  // attempts since the last one that streamed
  std::mt19937_64 rng;
  detail::ReceiverCounters counters;
  ClientStats io_stats;  // datagrams, bytes, reconnects, connects, rtt (age_ms unused)
  protocol::RttEstimator rtt;
  std::vector<float> new_ages;  // since the last publish
  bool stopped = false;

  // Lifecycle (session_connect.cpp).
  void start_io();
  void stop_io();
  void connect();
  void on_connected(const std::shared_ptr<Connection>& c);
  void lost(const std::shared_ptr<Connection>& c, std::string why);
  void rejected(const std::shared_ptr<Connection>& c, const protocol::Reject& reject);
  void teardown(const std::shared_ptr<Connection>& c);
  void schedule_reconnect(std::string why);
  void arm_timer(const std::shared_ptr<Connection>& c);
  void on_timer(const std::shared_ptr<Connection>& c);
  static Clock::time_point give_up_at(const Connection& c);
  static std::string silence_reason(const Connection& c);
  [[nodiscard]] bool current(const std::shared_ptr<Connection>& c) const {
    return c && !c->closed && c == conn;
  }

  // TCP control channel (session_control.cpp).
  void read_tcp(const std::shared_ptr<Connection>& c);
  void send_frame(const std::shared_ptr<Connection>& c, const protocol::ControlMessage& m);
  void write_next(const std::shared_ptr<Connection>& c);
  void on_message(const std::shared_ptr<Connection>& c, protocol::ControlMessage m);
  void on_welcome(const std::shared_ptr<Connection>& c, protocol::Welcome w);
  void send_command(const protocol::OperatorCommand& command);
  void notify_event(const protocol::Event& e);
  void notify_result(const protocol::OperatorResult& r);

  // UDP stream (session_stream.cpp).
  void wait_udp(const std::shared_ptr<Connection>& c);
  void on_udp_readable(const std::shared_ptr<Connection>& c);
  void on_datagram(const std::shared_ptr<Connection>& c, std::span<const uint8_t> d);
  void on_snapshot(const std::shared_ptr<Connection>& c, std::span<const uint8_t> d);
  void send_connect_request(const std::shared_ptr<Connection>& c);
  void send_challenge_response(const std::shared_ptr<Connection>& c);
  void send_update(const std::shared_ptr<Connection>& c);
  void send_datagram(const std::shared_ptr<Connection>& c, uint64_t packet,
                     const std::vector<uint8_t>& d);

  // Copies the io thread's counters into `stats` (under mu).
  void publish();
  void set_state(ConnectionState s);
  void set_state(ConnectionState s, std::string why);
};

}  // namespace throng::client
