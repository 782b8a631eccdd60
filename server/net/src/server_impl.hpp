#pragma once
// Server::Impl: everything the network thread owns, and the hand-off slots the simulation
// thread writes under short locks (frame, commands, inputs, tick times). Its methods are
// split by job over server.cpp (start, accept, timers, shutdown), control.cpp (the TCP
// messages), udp.cpp (datagram checks and the handshake) and snapshots.cpp (building, encoding
// and sending snapshots).

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>

#include "atomic_counters.hpp"
#include "connection.hpp"
#include "datagram_batch.hpp"
#include "encode_cache.hpp"
#include "session.hpp"
#include "throng/net/server.hpp"
#include "throng/protocol/crypto.hpp"
#include "tick_stats.hpp"

namespace throng::net {

struct Server::Impl final : detail::ConnectionOwner {
  Impl(const ServerConfig& config, const protocol::SceneInfo& scene,
       const protocol::Quantization& quantization);
  ~Impl() override;

  // ---- server.cpp ----
  sim::Status bind();
  void run();   // starts the network thread
  void stop();  // from ~Server: Bye to all, bounded flush, join
  void accept();
  // A connection handed over by the HTTP server (adopt_websocket), on the network thread.
  void on_websocket(boost::asio::ip::tcp::socket socket,
                    boost::beast::http::request<boost::beast::http::empty_body> request);
  [[nodiscard]] bool room_for_connection() const;
  void housekeeping();
  void send_stats();
  void begin_shutdown();
  // Bye, close after flushing, forget the session (PlayerLeft for players). `s` is gone after.
  void end_session(detail::Session& s, protocol::ByeReason reason, const std::string& text);
  void remove_session(uint32_t id);
  void broadcast(const detail::FramePtr& frame);
  // Keeps the events that describe the show as it is now (standing_*), for late joiners.
  void note_standing(const protocol::Event& event, const detail::FramePtr& frame);
  void send_standing(detail::Connection& c) const;

  // ---- control.cpp (ConnectionOwner) ----
  void on_message(const std::shared_ptr<detail::Connection>& c,
                  protocol::ControlMessage m) override;
  void on_bad_frame(const std::shared_ptr<detail::Connection>& c, protocol::Drop reason) override;
  void on_overflow(const std::shared_ptr<detail::Connection>& c) override;
  void on_closed(const std::shared_ptr<detail::Connection>& c) override;
  void on_bad_message(const std::shared_ptr<detail::Connection>& c) override;
  void on_snapshot_written(const std::shared_ptr<detail::Connection>& c, uint16_t seq) override;
  void on_refused(const std::shared_ptr<detail::Connection>& c, WsRefusal why) override;
  void hello_answered(detail::Connection& c);
  void on_hello(const std::shared_ptr<detail::Connection>& c, const protocol::Hello& hello);
  void reject(const std::shared_ptr<detail::Connection>& c, protocol::RejectCode code,
              std::string reason);
  void on_operator_command(detail::Session& s, const protocol::OperatorCommand& cmd);
  [[nodiscard]] bool secret_ok(const std::string& secret, const std::string& given) const;
  void on_track_set(detail::Session& s, protocol::TrackSet tracks);
  void remember_camera(detail::Session& s, const std::string& camera);
  uint32_t new_session_id();
  void push_command(Command command);

  // ---- udp.cpp ----
  void receive();
  void on_datagram(std::span<const uint8_t> data, const boost::asio::ip::udp::endpoint& from,
                   bool truncated);
  void on_connect_request(std::span<const uint8_t> data, const protocol::PacketHeader& h,
                          const boost::asio::ip::udp::endpoint& from);
  void on_challenge_response(detail::Session& s, std::span<const uint8_t> data,
                             const boost::asio::ip::udp::endpoint& from);
  void on_client_update(detail::Session& s, std::span<const uint8_t> data);
  void drop(protocol::Drop reason) { counters.drop(reason); }

  // ---- snapshots.cpp, baselines.cpp ----
  void on_frame();
  // False when the client's view of its own had to wait for the next frame.
  bool send_snapshot(detail::Session& s, const Frame& frame, detail::DatagramBatch& batch);
  struct SharedDecision {
    enum class Kind : uint8_t { Send, Wait, Own } kind = Kind::Own;
    detail::EncodedPtr enc;  // Send: what to send
  };
  SharedDecision shared_decision(detail::Session& s, const Frame& frame,
                                 const detail::SentSnapshot* base, double budget,
                                 double per_snapshot);
  void transmit(detail::Session& s, const detail::EncodedPtr& enc, const detail::SentSnapshot* base,
                const Frame& frame, bool shared, detail::DatagramBatch& batch);
  // WebSocket: the parts as channel-2 messages; the bytes that cost the budget.
  size_t transmit_ws(detail::Session& s, const detail::EncodedPtr& enc,
                     const protocol::SnapshotPacketHeader& header);
  [[nodiscard]] bool sealed_for(const detail::Session& s) const {
    return config.encrypt && s.transport == detail::Transport::Udp;
  }
  void count_baselines();
  void learn_usual_cost(const Frame& frame);
  protocol::ViewPtr canonical(const protocol::ViewPtr& view);
  [[nodiscard]] const detail::SentSnapshot* choose_baseline(const detail::Session& s) const;

  // ---- state ----
  ServerConfig config;
  protocol::SceneInfo scene;
  protocol::Quantization quant;
  uint32_t ticks_per_snapshot = 1;

  // Declared first among the Asio objects, so destroyed after every socket and timer.
  boost::asio::io_context io;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work;
  boost::asio::ip::tcp::acceptor acceptor;
  boost::asio::ip::udp::socket udp;
  boost::asio::steady_timer housekeeping_timer;
  boost::asio::steady_timer shutdown_timer;
  std::thread thread;
  uint16_t bound_port = 0;

  detail::AtomicCounters counters;
  detail::TickStats tick_stats;
  std::unique_ptr<protocol::TokenAuthority> tokens;
  protocol::SessionKey compare_key{};  // for constant-time secret comparison

  // Network thread only.
  std::unordered_set<std::shared_ptr<detail::Connection>> connections;
  std::unordered_map<uint32_t, std::unique_ptr<detail::Session>> sessions;
  size_t ws_connections = 0;     // of `connections`, WebSockets
  size_t ws_awaiting_hello = 0;  // of those, not answered a Hello yet
  detail::EncodeCache cache;
  std::vector<std::pair<const void*, uint32_t>> popularity;  // this frame: (view, clients)
  std::vector<detail::Session*> order;                       // this frame's streaming sessions
  size_t first_in_line = 0;  // where the next frame starts (round robin for own views)
  double own_views_ms = 0;   // spent on views of their own this frame
  double shared_delta_bits_per_agent = 0;              // usual cost of a shared delta (EWMA)
  uint32_t frames_since_usual = 1'000'000;             // since the last sample of it
  protocol::ViewPtr prev_frame_view;                   // for reference encodes
  std::unique_ptr<detail::DatagramBatch> frame_batch;  // made on the first frame, reused
  // This frame's reconstructions: raw → canonical, and the canonical ones by content hash.
  std::vector<std::pair<const protocol::View*, protocol::ViewPtr>> canon_of;
  std::vector<std::pair<uint64_t, protocol::ViewPtr>> canon_views;
  detail::Clock::time_point next_stats{};
  bool stopping = false;
  bool accepting = false;
  uint32_t last_tick = 0;  // newest frame's tick (for events)
  // The events that say what the show is now: the newest ModeChange and each team's newest
  // Score of this round. Events go out only when something changes, so a client that joins
  // later gets these right after its Welcome (SPEC.md §3.5), or its HUD would know nothing.
  detail::FramePtr standing_mode;
  std::vector<std::pair<uint32_t, detail::FramePtr>> standing_scores;  // (team, Score)
  uint32_t frame_ticks = 1;           // ticks between the last two frames sent
  std::vector<uint8_t> recv_storage;  // receive buffers for recvmmsg

  // Hand-off from the simulation thread.
  std::mutex frame_mutex;
  std::optional<Frame> frame_slot;
  bool frame_posted = false;
  std::mutex command_mutex;
  std::vector<Command> commands;
  std::unordered_map<uint32_t, protocol::ClientInput> pending_inputs;  // newest per session
  // Newest TrackSet per (session, camera) not yet taken, in arrival order of their first set.
  std::vector<TracksReceived> pending_tracks;
  // Every vision session's Session::cameras, for the simulation thread (vision_cameras()).
  mutable std::mutex vision_mutex;
  std::vector<VisionCamera> vision_cameras;
};

}  // namespace throng::net
