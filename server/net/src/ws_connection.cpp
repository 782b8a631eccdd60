#include "ws_connection.hpp"

#include <array>
#include <span>
#include <string_view>

#include <boost/asio/buffer.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/http/write.hpp>
#include <boost/beast/websocket/error.hpp>

namespace throng::net::detail {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;

WsConnection::WsConnection(asio::ip::tcp::socket socket,
                           beast::http::request<beast::http::empty_body> request,
                           ConnectionOwner& owner, size_t queue_bytes)
    : Connection(owner, socket),
      ws_(std::move(socket)),
      request_(std::move(request)),
      queue_cap_(queue_bytes) {
  boost::system::error_code ec;
  ws_.next_layer().set_option(asio::ip::tcp::no_delay(true), ec);
  ws_.read_message_max(kMaxClientMessageBytes);
  ws_.binary(true);
  ws_.auto_fragment(false);  // one message, one frame: what ws_message_cost counts
  // No idle timeout and no pings of Beast's: the server's own timeouts (Hello, linger) apply,
  // and a spectator that is silent after its Hello is normal. The upgrade answer itself is
  // bounded by the Hello timeout (housekeeping closes connections without a session).
  websocket::stream_base::timeout t{};
  t.handshake_timeout = websocket::stream_base::none();
  t.idle_timeout = websocket::stream_base::none();
  t.keep_alive_pings = false;
  ws_.set_option(t);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& res) { res.set(beast::http::field::server, "throng"); }));
}

void WsConnection::start() {
  ws_.async_accept(request_, [self = std::static_pointer_cast<WsConnection>(shared_from_this())](
                                 boost::system::error_code ec) {
    if (!self->open_) return;
    if (ec) {  // not a valid upgrade (Beast answered 400) or the peer left
      self->owner_.on_refused(self, WsRefusal::Handshake);
      self->close();
      return;
    }
    self->accepted_ = true;
    self->request_ = {};
    self->read();
    self->write();  // what was queued meanwhile; then the close, if one was asked for
  });
}

void WsConnection::refuse(unsigned status, std::string body) {
  namespace http = beast::http;
  refusal_ = std::make_unique<http::response<http::string_body>>(static_cast<http::status>(status),
                                                                 request_.version());
  refusal_->set(http::field::server, "throng");
  refusal_->set(http::field::content_type, "text/plain; charset=utf-8");
  refusal_->keep_alive(false);
  refusal_->body() = std::move(body);
  refusal_->prepare_payload();
  begin_closing();  // housekeeping's linger bound covers a peer that does not read it
  http::async_write(ws_.next_layer(), *refusal_,
                    [self = std::static_pointer_cast<WsConnection>(shared_from_this())](
                        boost::system::error_code, size_t) { self->close(); });
}

void WsConnection::read() {
  in_.clear();
  ws_.async_read(in_, [self = std::static_pointer_cast<WsConnection>(shared_from_this())](
                          boost::system::error_code ec, size_t) {
    if (!self->open_) return;
    if (ec) {
      // Over the size limit: Beast has already begun the closing handshake (1009).
      if (ec == websocket::error::message_too_big) self->owner_.on_bad_message(self);
      self->close();  // the peer closed, or a protocol error: the session ends like TCP's
      return;
    }
    if (!self->closing_) self->on_message();
    if (self->open_) self->read();  // lingering: discard until the closing handshake ends
  });
}

void WsConnection::on_message() {
  auto self = shared_from_this();
  const auto data = in_.cdata();
  const std::span<const uint8_t> bytes(static_cast<const uint8_t*>(data.data()), data.size());
  if (ws_.got_text() || bytes.empty() || bytes[0] != kWsControlChannel) {
    bad_message();  // text, empty, channel 2 (server → client only), unknown
    return;
  }
  // Exactly one frame: its length must cover the rest of the message, no more, no less. The
  // parser's cap is §3.1's, as on TCP (SPEC.md §11.4): a length under it that the message
  // does not hold is a cut frame; the message itself is already at most 64 KiB.
  protocol::FrameParser parser;
  parser.feed(bytes.subspan(1));
  auto next = parser.next();
  if (!next) {
    owner_.on_bad_frame(self, protocol::Drop::Truncated);
    bad_message();
    return;
  }
  if (!*next) {
    owner_.on_bad_frame(self, next->error());
    bad_message();
    return;
  }
  if (parser.buffered() != 0) {
    owner_.on_bad_frame(self, protocol::Drop::BadValue);  // trailing bytes after the frame
    bad_message();
    return;
  }
  owner_.on_message(self, std::move(**next));
}

void WsConnection::bad_message() {
  auto self = shared_from_this();
  owner_.on_bad_message(self);
  const auto now = Clock::now();
  if (bad_count_ == 0 || seconds_between(bad_since_, now) > 1.0) {
    bad_since_ = now;
    bad_count_ = 0;
  }
  if (++bad_count_ > kMaxBadMessagesPerSecond) {
    owner_.on_refused(self, WsRefusal::BadMessages);
    close_after_flush();  // reads stop; what is queued still goes, then the close
  }
}

bool WsConnection::send_frame(FramePtr frame) {
  return enqueue({kWsControlChannel, std::move(frame), nullptr, std::nullopt});
}

bool WsConnection::send_datagram(FramePtr head, FramePtr part,
                                 std::optional<uint16_t> last_part_of) {
  return enqueue({kWsSnapshotChannel, std::move(head), std::move(part), last_part_of});
}

bool WsConnection::enqueue(Out out) {
  if (!open_ || closing_ || failed_ || !out.bytes) return false;
  const size_t size = ws_message_cost(out.size());
  if (queued_bytes_ + size > queue_cap_) {
    // The peer is not reading. Closing now could pull the session out from under a caller
    // that is still using it (a snapshot tick), so the close runs next.
    failed_ = true;
    auto self = shared_from_this();
    owner_.on_overflow(self);
    asio::post(ws_.get_executor(), [self] { self->close(); });
    return false;
  }
  queued_bytes_ += size;
  queue_.push_back(std::move(out));
  write();
  return true;
}

void WsConnection::write() {
  if (!accepted_ || writing_ || !open_ || failed_) return;
  if (queue_.empty()) {
    if (closing_) finish();
    return;
  }
  writing_ = true;
  channel_ = queue_.front().channel;
  const Out& out = queue_.front();
  const std::array<asio::const_buffer, 3> buffers{
      asio::buffer(&channel_, 1), asio::buffer(*out.bytes),
      out.tail ? asio::buffer(*out.tail) : asio::const_buffer()};
  ws_.async_write(buffers, [self = std::static_pointer_cast<WsConnection>(shared_from_this())](
                               boost::system::error_code ec, size_t) {
    self->writing_ = false;
    if (!self->open_) return;
    if (ec) {
      self->close();
      return;
    }
    const Out done = std::move(self->queue_.front());
    self->queue_.pop_front();
    self->queued_bytes_ -= ws_message_cost(done.size());
    if (done.seq) self->owner_.on_snapshot_written(self, *done.seq);
    if (self->open_) self->write();
  });
}

void WsConnection::close_after_flush() {
  if (!open_ || closing_) return;
  begin_closing();
  if (accepted_ && !writing_ && queue_.empty()) finish();
}

// The closing handshake: our close frame, then Beast waits for the peer's and tears the TCP
// connection down. A peer that never answers is closed by the owner after its linger bound.
void WsConnection::finish() {
  ws_.async_close(websocket::close_code::normal,
                  [self = std::static_pointer_cast<WsConnection>(shared_from_this())](
                      boost::system::error_code) { self->close(); });
}

void WsConnection::close() {
  if (!open_) return;
  open_ = false;
  boost::system::error_code ec;
  auto& socket = ws_.next_layer();
  socket.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  socket.close(ec);
  queue_.clear();
  queued_bytes_ = 0;
  owner_.on_closed(shared_from_this());
}

}  // namespace throng::net::detail
