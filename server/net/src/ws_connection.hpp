#pragma once
// A WebSocket spectator's connection (SPEC.md §11) on the network thread: the socket came in
// on the HTTP port and was handed over (Server::adopt_websocket) with the upgrade request
// already parsed; this accepts it, then reads messages and writes a bounded queue of them.
//
// Every message is binary: one channel byte, then a payload.
//   0x01  one control frame exactly as on TCP (u32 length, u8 type, body), either way;
//   0x02  one snapshot datagram exactly as over UDP (server → client only, never sealed).
// A message that is not one well-formed channel-1 frame is dropped and reported
// (on_bad_message, plus on_bad_frame with the reason when the frame itself is malformed); one
// over kMaxClientMessageBytes ends the connection, as an oversized TCP frame does, and so do
// more than kMaxBadMessagesPerSecond bad ones within a second (on_refused): a page gone wrong
// would otherwise cost the network thread a parse per message for as long as it likes.
//
// Writes go one message at a time (Beast allows one write in flight); when the last part of a
// snapshot has been written the owner hears of it (on_snapshot_written): the stream is
// reliable and ordered, so that is the acknowledgement (no ClientUpdate on this transport).
// A full queue means a slow reader: the owner is told and the connection closes, but only
// after the current call returns (posted), since the caller may be in the middle of a frame.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/websocket/stream.hpp>

#include "connection.hpp"

namespace throng::net::detail {

inline constexpr uint8_t kWsControlChannel = 0x01;
inline constexpr uint8_t kWsSnapshotChannel = 0x02;
// Client messages: a Hello or a Bye is far below this; more is not a spectator talking.
inline constexpr size_t kMaxClientMessageBytes = 64 * 1024;
inline constexpr uint32_t kMaxBadMessagesPerSecond = 32;

// What a server message of `bytes` (after the channel byte) costs on the wire: the channel
// byte and the unmasked frame header, whose length field grows with the payload (RFC 6455
// §5.2: 7 bits up to 125, then 16 bits up to 65535, then 64 bits).
constexpr size_t ws_message_cost(size_t bytes) {
  const size_t payload = bytes + 1;
  const size_t header = payload < 126 ? 2 : payload <= 0xFFFF ? 4 : 10;
  return payload + header;
}

class WsConnection final : public Connection {
public:
  WsConnection(boost::asio::ip::tcp::socket socket,
               boost::beast::http::request<boost::beast::http::empty_body> request,
               ConnectionOwner& owner, size_t queue_bytes);

  void start() override;  // answers the upgrade, then reads
  // Instead of start(): answers the upgrade request with `status` and closes.
  void refuse(unsigned status, std::string body);
  void close_after_flush() override;
  void close() override;
  [[nodiscard]] bool websocket() const override { return true; }

  // Queues one snapshot datagram (channel 2): `head` (this client's packet header) then
  // `part` (the encoded part, shared by every client sent it), as one message. `last_part_of`:
  // the snapshot's seq when this is its last part, reported through on_snapshot_written once
  // written. False as send().
  bool send_datagram(FramePtr head, FramePtr part, std::optional<uint16_t> last_part_of);

private:
  struct Out {
    uint8_t channel = kWsControlChannel;
    FramePtr bytes;
    FramePtr tail;  // more of the same message (a snapshot part after its header), or null
    std::optional<uint16_t> seq;
    [[nodiscard]] size_t size() const { return bytes->size() + (tail ? tail->size() : 0); }
  };
  bool send_frame(FramePtr frame) override;
  bool enqueue(Out out);
  void read();
  void on_message();
  void write();
  void finish();  // the closing handshake, once the queue is empty
  void bad_message();

  boost::beast::websocket::stream<boost::asio::ip::tcp::socket> ws_;
  boost::beast::http::request<boost::beast::http::empty_body> request_;
  size_t queue_cap_;
  boost::beast::flat_buffer in_;
  std::deque<Out> queue_;
  size_t queued_bytes_ = 0;
  uint8_t channel_ = 0;  // the channel byte of the message being written (its buffer)
  std::unique_ptr<boost::beast::http::response<boost::beast::http::string_body>> refusal_;
  Clock::time_point bad_since_{};  // the start of the second bad_count_ counts in
  uint32_t bad_count_ = 0;
  bool accepted_ = false;
  bool writing_ = false;
  bool failed_ = false;  // overflowed: the close is posted, nothing more goes out
};

}  // namespace throng::net::detail
