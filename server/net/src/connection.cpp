#include "connection.hpp"

#include <boost/asio/buffer.hpp>
#include <boost/asio/write.hpp>

namespace throng::net::detail {

namespace asio = boost::asio;

namespace {
constexpr size_t kMaxGather = 64;  // frames per write call
}

Connection::Connection(ConnectionOwner& owner, const asio::ip::tcp::socket& socket)
    : owner_(owner), opened_(Clock::now()) {
  boost::system::error_code ec;
  const auto ep = socket.remote_endpoint(ec);
  if (!ec) remote_ = ep.address();
}

TcpConnection::TcpConnection(asio::ip::tcp::socket socket, ConnectionOwner& owner,
                             size_t queue_bytes)
    : Connection(owner, socket), socket_(std::move(socket)), queue_cap_(queue_bytes) {
  boost::system::error_code ec;
  socket_.set_option(asio::ip::tcp::no_delay(true), ec);  // small frames, sent at once
}

void TcpConnection::start() {
  read();
}

void TcpConnection::read() {
  socket_.async_read_some(asio::buffer(read_buf_),
                          [self = std::static_pointer_cast<TcpConnection>(shared_from_this())](
                              boost::system::error_code ec, size_t n) {
                            if (!self->open_) return;
                            if (ec) {  // error or EOF: after a linger, the peer has closed
                              self->close();
                              return;
                            }
                            if (self->closing_) {
                              self->read();  // lingering: discard until the peer closes
                              return;
                            }
                            self->on_read(n);
                          });
}

void TcpConnection::on_read(size_t n) {
  parser_.feed(std::span<const uint8_t>(read_buf_.data(), n));
  auto self = shared_from_this();
  while (open_ && !closing_) {
    auto next = parser_.next();
    if (!next) break;
    if (!*next) {
      owner_.on_bad_frame(self, next->error());
      if (parser_.broken()) {  // an oversized frame: the stream cannot be framed any more
        close();
        return;
      }
      continue;
    }
    owner_.on_message(self, std::move(**next));
  }
  if (open_) read();
}

bool TcpConnection::send_frame(FramePtr frame) {
  if (!open_ || closing_ || !frame) return false;
  if (queued_bytes_ + frame->size() > queue_cap_) {
    // The peer is not reading: keeping its frames would only grow memory without bound.
    owner_.on_overflow(shared_from_this());
    close();
    return false;
  }
  queued_bytes_ += frame->size();
  queue_.push_back(std::move(frame));
  if (writing_ == 0) write();
  return true;
}

void TcpConnection::write() {
  if (queue_.empty()) {
    if (closing_) linger();
    return;
  }
  std::vector<asio::const_buffer> bufs;
  writing_ = std::min(queue_.size(), kMaxGather);
  bufs.reserve(writing_);
  for (size_t i = 0; i < writing_; ++i) bufs.emplace_back(asio::buffer(*queue_[i]));
  asio::async_write(socket_, bufs,
                    [self = std::static_pointer_cast<TcpConnection>(shared_from_this())](
                        boost::system::error_code ec, size_t) {
                      if (!self->open_) return;
                      if (ec) {
                        self->close();
                        return;
                      }
                      for (size_t i = 0; i < self->writing_; ++i) {
                        self->queued_bytes_ -= self->queue_.front()->size();
                        self->queue_.pop_front();
                      }
                      self->writing_ = 0;
                      self->write();
                    });
}

void TcpConnection::close_after_flush() {
  if (!open_ || closing_) return;
  begin_closing();
  if (writing_ == 0 && queue_.empty()) linger();
}

// Half-close, then wait for the peer's EOF (the read loop discards what still comes). Closing
// at once could reset the connection while our last frames (a Reject, a Bye) are still in the
// peer's receive queue, and it would never read them. The owner closes lingerers after a
// bound (closing_since()).
void TcpConnection::linger() {
  boost::system::error_code ec;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_send, ec);
  if (ec) close();
}

void TcpConnection::close() {
  if (!open_) return;
  open_ = false;
  boost::system::error_code ec;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  socket_.close(ec);
  queue_.clear();
  queued_bytes_ = 0;
  owner_.on_closed(shared_from_this());
}

}  // namespace throng::net::detail
