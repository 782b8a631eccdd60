#pragma once
// One TCP control connection on the network thread: a read loop through protocol::FrameParser
// and a bounded write queue. A peer that stops reading fills the queue and is disconnected
// (its owner is told why); writes never wait on one connection at the expense of another.

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include <boost/asio/ip/tcp.hpp>

#include "clock.hpp"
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
};

class Connection : public std::enable_shared_from_this<Connection> {
public:
  Connection(boost::asio::ip::tcp::socket socket, ConnectionOwner& owner, size_t queue_bytes);

  void start();
  // Queues one frame. False when the connection is closing or the queue is full (then the
  // connection is closed and the owner told through on_overflow).
  bool send(FramePtr frame);
  bool send(const protocol::ControlMessage& m) { return send(make_frame(m)); }
  // Stops reading; closes once everything queued has been written.
  void close_after_flush();
  void close();

  [[nodiscard]] bool open() const { return open_; }
  [[nodiscard]] bool closing() const { return closing_; }
  [[nodiscard]] const boost::asio::ip::address& remote() const { return remote_; }
  [[nodiscard]] Clock::time_point opened() const { return opened_; }
  [[nodiscard]] Clock::time_point closing_since() const { return closing_since_; }

  uint32_t session = 0;  // 0 until Welcome

private:
  void read();
  void on_read(size_t n);
  void write();
  void linger();

  boost::asio::ip::tcp::socket socket_;
  ConnectionOwner& owner_;
  size_t queue_cap_;
  boost::asio::ip::address remote_;
  Clock::time_point opened_;
  Clock::time_point closing_since_{};
  protocol::FrameParser parser_;
  std::array<uint8_t, 16 * 1024> read_buf_{};
  std::deque<FramePtr> queue_;
  size_t queued_bytes_ = 0;
  size_t writing_ = 0;  // frames of queue_ in the write in flight
  bool open_ = true;
  bool closing_ = false;
};

}  // namespace throng::net::detail
