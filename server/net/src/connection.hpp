#pragma once
// A client's control connection on the network thread, over one of two transports:
//   - TcpConnection: the TCP control channel (SPEC.md §3), a read loop through
//     protocol::FrameParser and a bounded write queue;
//   - WsConnection (ws_connection.hpp): a WebSocket from the HTTP port (SPEC.md §11), which
//     carries the same control frames and, for spectators, the snapshot datagrams too.
// Either way a peer that stops reading fills the bounded queue and is disconnected (its owner
// is told why); writes never wait on one connection at the expense of another.

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include <boost/asio/ip/tcp.hpp>

#include "clock.hpp"
#include "throng/net/server.hpp"
#include "throng/protocol/control.hpp"

namespace throng::net::detail {

using FramePtr = std::shared_ptr<const std::vector<uint8_t>>;

inline FramePtr make_frame(const protocol::ControlMessage& m) {
  return std::make_shared<const std::vector<uint8_t>>(protocol::encode_frame(m));
}

class Connection;

// What a connection reports; implemented by the server. Called on the network thread.
class ConnectionOwner {
public:
  virtual ~ConnectionOwner() = default;
  virtual void on_message(const std::shared_ptr<Connection>& c, protocol::ControlMessage m) = 0;
  virtual void on_bad_frame(const std::shared_ptr<Connection>& c, protocol::Drop reason) = 0;
  virtual void on_overflow(const std::shared_ptr<Connection>& c) = 0;  // slow reader
  virtual void on_closed(const std::shared_ptr<Connection>& c) = 0;    // exactly once
  // WebSocket only: a message that is not one well-formed control frame on channel 1.
  virtual void on_bad_message(const std::shared_ptr<Connection>& c) = 0;
  // WebSocket only: snapshot `seq` has been written to the socket in full (its last part).
  virtual void on_snapshot_written(const std::shared_ptr<Connection>& c, uint16_t seq) = 0;
  // WebSocket only: refused or closed early, for `why` (counted).
  virtual void on_refused(const std::shared_ptr<Connection>& c, WsRefusal why) = 0;
};

class Connection : public std::enable_shared_from_this<Connection> {
public:
  virtual ~Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  virtual void start() = 0;
  // Queues one control frame. False when the connection is closing or the queue is full (then
  // the connection is closed and the owner told through on_overflow).
  bool send(FramePtr frame) { return send_frame(std::move(frame)); }
  bool send(const protocol::ControlMessage& m) { return send_frame(make_frame(m)); }
  // Stops reading; closes once everything queued has been written.
  virtual void close_after_flush() = 0;
  virtual void close() = 0;
  [[nodiscard]] virtual bool websocket() const = 0;

  [[nodiscard]] bool open() const { return open_; }
  [[nodiscard]] bool closing() const { return closing_; }
  [[nodiscard]] const boost::asio::ip::address& remote() const { return remote_; }
  [[nodiscard]] Clock::time_point opened() const { return opened_; }
  [[nodiscard]] Clock::time_point closing_since() const { return closing_since_; }

  uint32_t session = 0;        // 0 until Welcome
  bool awaiting_hello = true;  // until its Hello is answered (Welcome or Reject)

protected:
  Connection(ConnectionOwner& owner, const boost::asio::ip::tcp::socket& socket);
  virtual bool send_frame(FramePtr frame) = 0;
  void begin_closing() {
    closing_ = true;
    closing_since_ = Clock::now();
  }

  ConnectionOwner& owner_;
  boost::asio::ip::address remote_;
  Clock::time_point opened_;
  Clock::time_point closing_since_{};
  bool open_ = true;
  bool closing_ = false;
};

class TcpConnection final : public Connection {
public:
  TcpConnection(boost::asio::ip::tcp::socket socket, ConnectionOwner& owner, size_t queue_bytes);

  void start() override;
  void close_after_flush() override;
  void close() override;
  [[nodiscard]] bool websocket() const override { return false; }

private:
  bool send_frame(FramePtr frame) override;
  void read();
  void on_read(size_t n);
  void write();
  void linger();

  boost::asio::ip::tcp::socket socket_;
  size_t queue_cap_;
  protocol::FrameParser parser_;
  std::array<uint8_t, 16 * 1024> read_buf_{};
  std::deque<FramePtr> queue_;
  size_t queued_bytes_ = 0;
  size_t writing_ = 0;  // frames of queue_ in the write in flight
};

}  // namespace throng::net::detail
