#pragma once
// A vision process's side of the control channel (protocol/SPEC.md §3.10): connects to the
// server as Role::Vision, waits for the Welcome, then writes TrackSet frames, on a thread of
// its own (Boost.Asio). send() never blocks and never queues more than one set: the newest
// replaces one not yet written (a slow or absent server costs old track sets, never memory or
// the caller's time). A server that goes away is reconnected with backoff (0.25 s doubling to
// 5 s); a server that refuses the credentials or the protocol version stops the sender for good
// (status().fatal), since retrying cannot help.
//
// The server may forward an operator's command for the camera (RelearnBackground, SPEC.md
// §3.6) over the same connection: it goes to on_command, and nothing is answered.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "throng/protocol/control.hpp"
#include "throng/sim/status.hpp"

namespace throng::net {

struct TrackSenderOptions {
  std::string host = "127.0.0.1";  // name or address of the server
  uint16_t port = 7777;
  std::string name = "throng-vision";  // Hello name, shown to operators
  std::string secret;                  // the server's vision secret
  double backoff_min_s = 0.25;         // first wait after a failed or lost connection
  double backoff_max_s = 5.0;
  double handshake_timeout_s = 5.0;  // connect + Welcome, per attempt
  // Each OperatorCommand the server sends, on the sender's thread: it must not block.
  std::function<void(const protocol::OperatorCommand&)> on_command;
};

struct TrackSenderStatus {
  bool connected = false;        // Welcome received, connection up
  bool fatal = false;            // refused for good (credentials, version): no more attempts
  uint32_t session_id = 0;       // of the current connection (0: none)
  uint64_t sent = 0;             // track sets written to the socket
  uint64_t coalesced = 0;        // replaced by a newer one before they were written
  uint64_t welcomes = 0;         // handshakes completed
  uint64_t reconnects = 0;       // handshakes completed after a lost or failed connection
  uint64_t failed_attempts = 0;  // connection attempts that ended before or without a Welcome
  uint64_t commands = 0;         // OperatorCommands received from the server
  std::string last_error;        // the latest failure, for people ("" when none yet)
};

class TrackSender {
public:
  // Starts the thread; the first connection attempt begins at once. Errors only for options
  // that can never work (empty host, port 0, bad backoff).
  static sim::Result<std::unique_ptr<TrackSender>> start(TrackSenderOptions options);
  ~TrackSender();  // stop()
  TrackSender(const TrackSender&) = delete;
  TrackSender& operator=(const TrackSender&) = delete;

  // Hands over the newest set; any thread, never blocks. While not connected the set waits
  // (replaced by newer ones) and goes out first once the Welcome arrives.
  void send(protocol::TrackSet tracks);
  [[nodiscard]] TrackSenderStatus status() const;
  void stop();  // sends Bye when connected, closes, joins; idempotent

private:
  struct Impl;
  explicit TrackSender(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace throng::net
