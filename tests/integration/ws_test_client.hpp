#pragma once
// A WebSocket spectator for tests (SPEC.md §11): a Boost.Beast client on an io_context of
// its own, driven from the test's thread with bounded waits, and a decoder on top that does
// what the browser does: Hello, Welcome, then snapshots decoded in order against the last 32
// it holds by seq. It can also misbehave (text, bad channels, garbage, stop reading).

#include <gtest/gtest.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <boost/asio/buffer.hpp>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/websocket.hpp>

#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/protocol/version.hpp"

namespace throng::test {

using WsMs = std::chrono::milliseconds;

class WsClient {
public:
  // Connects to 127.0.0.1:port and asks for an upgrade on `path`; ok() says whether it
  // worked (status() is the answer's HTTP status). A small `rcvbuf` (bytes) makes a slow
  // reader fill up sooner; `origin`, when not empty, is sent as a browser page's would be.
  explicit WsClient(uint16_t port, int rcvbuf = 0, const std::string& path = "/ws",
                    const std::string& origin = "") {
    namespace asio = boost::asio;
    boost::system::error_code ec;
    auto& sock = ws_.next_layer();
    sock.open(asio::ip::tcp::v4(), ec);
    if (ec) return;
    if (rcvbuf > 0)
      ::setsockopt(sock.native_handle(), SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sock.connect({asio::ip::make_address("127.0.0.1"), port}, ec);
    if (ec) return;
    ws_.binary(true);
    ws_.read_message_max(1u << 20);  // a Welcome carries the scene: up to 256 KiB
    if (!origin.empty()) {
      ws_.set_option(boost::beast::websocket::stream_base::decorator(
          [origin](boost::beast::websocket::request_type& r) {
            r.set(boost::beast::http::field::origin, origin);
          }));
    }
    bool done = false;
    ws_.async_handshake(response_, "127.0.0.1:" + std::to_string(port), path,
                        [&](boost::system::error_code e) {
                          done = true;
                          ec = e;
                        });
    run_until(done, WsMs(5000));
    ok_ = done && !ec;
  }

  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] unsigned status() const { return response_.result_int(); }
  [[nodiscard]] size_t largest_message() const { return largest_; }
  [[nodiscard]] bool closed() const { return closed_; }
  [[nodiscard]] uint64_t bytes_received() const { return bytes_; }  // messages, channel byte in

  bool send_message(std::span<const uint8_t> bytes, bool text = false) {
    if (!ok_ || closed_) return false;
    ws_.text(text);
    bool done = false;
    boost::system::error_code ec;
    ws_.async_write(boost::asio::buffer(bytes.data(), bytes.size()),
                    [&](boost::system::error_code e, size_t) {
                      done = true;
                      ec = e;
                    });
    run_until(done, WsMs(5000));
    ws_.text(false);
    return done && !ec;
  }
  bool send_control(const protocol::ControlMessage& m) {
    std::vector<uint8_t> bytes{0x01};
    const auto frame = protocol::encode_frame(m);
    bytes.insert(bytes.end(), frame.begin(), frame.end());
    return send_message(bytes);
  }

  // The next message within `timeout`; nullopt on a timeout (the read stays pending for the
  // next call) or when the connection ended (closed()).
  std::optional<std::vector<uint8_t>> read(WsMs timeout) {
    if (!ok_ || closed_) return std::nullopt;
    if (!reading_) {
      reading_ = true;
      ready_ = false;
      in_.clear();
      ws_.async_read(in_, [this](boost::system::error_code e, size_t) {
        ready_ = true;
        read_ec_ = e;
      });
    }
    run_until(ready_, timeout);
    if (!ready_) return std::nullopt;
    reading_ = false;
    if (read_ec_) {
      closed_ = true;
      return std::nullopt;
    }
    const auto d = in_.cdata();
    const auto* p = static_cast<const uint8_t*>(d.data());
    bytes_ += d.size();
    largest_ = std::max(largest_, d.size());
    return std::vector<uint8_t>(p, p + d.size());
  }

  // Reads and discards until the server closes, within `timeout`.
  bool wait_closed(WsMs timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!closed_ && std::chrono::steady_clock::now() < until) {
      read(std::chrono::duration_cast<WsMs>(until - std::chrono::steady_clock::now()));
    }
    return closed_;
  }
  [[nodiscard]] boost::beast::websocket::close_reason close_reason() const { return ws_.reason(); }

private:
  void run_until(const bool& flag, WsMs timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!flag && std::chrono::steady_clock::now() < until) {
      io_.restart();
      io_.run_one_until(until);
    }
  }

  boost::asio::io_context io_;
  boost::beast::websocket::stream<boost::asio::ip::tcp::socket> ws_{io_};
  boost::beast::flat_buffer in_;
  bool ok_ = false, closed_ = false, reading_ = false, ready_ = false;
  boost::system::error_code read_ec_;
  uint64_t bytes_ = 0;
  size_t largest_ = 0;
  boost::beast::websocket::response_type response_;
};

// The decoding spectator: control frames on channel 1, snapshot datagrams on channel 2.
class WsSpectator {
public:
  // `q`: the server's quantization; a default (invalid) one is taken from the Welcome.
  explicit WsSpectator(uint16_t port, const protocol::Quantization& q = {}, int rcvbuf = 0,
                       const std::string& origin = "")
      : ws(port, rcvbuf, "/ws", origin), quant_(q) {}

  // Hello, then messages until a Welcome or a Reject (within 5 s).
  bool hello(protocol::Role role = protocol::Role::Spectator,
             uint16_t version = protocol::kProtocolVersion) {
    protocol::Hello h;
    h.version = version;
    h.role = role;
    h.name = "ws test";
    if (!ws.send_control(h)) return false;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!welcome && !reject && !ws.closed() && std::chrono::steady_clock::now() < until) {
      pump(WsMs(100));
    }
    return welcome.has_value();
  }

  // Handles one message if one comes within `timeout`; true when a snapshot completed.
  bool pump(WsMs timeout) {
    auto m = ws.read(timeout);
    if (!m) return false;
    if (m->empty()) {
      ++bad_messages;
      return false;
    }
    const std::span<const uint8_t> payload(m->data() + 1, m->size() - 1);
    if ((*m)[0] == 0x01) return on_control(payload);
    if ((*m)[0] == 0x02) {
      snapshot_bytes_ += m->size();
      return on_datagram(payload);
    }
    ++bad_messages;
    return false;
  }

  // Pumps until `n` more snapshots completed, within `timeout`.
  bool receive(uint64_t n, WsMs timeout = WsMs(5000)) {
    const uint64_t target = snapshots + n;
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (snapshots < target && !ws.closed() && std::chrono::steady_clock::now() < until) {
      pump(WsMs(50));
    }
    return snapshots >= target;
  }

  WsClient ws;
  std::optional<protocol::Welcome> welcome;
  std::optional<protocol::Reject> reject;
  std::optional<protocol::Bye> bye;
  std::vector<protocol::Event> events;
  uint64_t stats = 0, snapshots = 0, full_snapshots = 0, deltas = 0, decode_failures = 0,
           bad_messages = 0;
  std::shared_ptr<const protocol::View> latest;  // the newest snapshot decoded
  size_t largest_snapshot_bytes = 0;             // its messages, channel bytes included

private:
  bool on_control(std::span<const uint8_t> payload) {
    protocol::FrameParser parser;
    parser.feed(payload);
    auto next = parser.next();
    if (!next || !*next || parser.buffered() != 0) {
      ++bad_messages;
      return false;
    }
    auto& m = **next;
    if (auto* w = std::get_if<protocol::Welcome>(&m)) {
      welcome = *w;
      if (!quant_.valid()) {  // not given: the scene's, as a client derives it
        quant_.min_x = w->scene.min_x;
        quant_.min_y = w->scene.min_y;
        quant_.max_x = w->scene.max_x;
        quant_.max_y = w->scene.max_y;
        quant_.tick_rate = w->tick_rate;
      }
    }
    if (auto* r = std::get_if<protocol::Reject>(&m)) reject = *r;
    if (auto* b = std::get_if<protocol::Bye>(&m)) bye = *b;
    if (auto* e = std::get_if<protocol::Event>(&m)) events.push_back(*e);
    if (std::holds_alternative<protocol::ServerStats>(m)) ++stats;
    return false;
  }

  bool on_datagram(std::span<const uint8_t> d) {
    if (!welcome) {
      ++decode_failures;  // snapshots before the Welcome
      return false;
    }
    auto pkt = protocol::read_snapshot_packet(d, welcome->session_key, false);
    if (!pkt || pkt->header.session_id != welcome->session_id) {
      ++decode_failures;
      return false;
    }
    const auto& h = pkt->header;
    const protocol::View* base = nullptr;
    if (h.baseline_seq != protocol::kNoBaselineSeq) {
      for (const auto& [seq, v] : views_) {
        if (seq == h.baseline_seq) base = v.get();
      }
      if (!base) {
        ++decode_failures;  // a baseline this client never had or let go of
        return false;
      }
    }
    auto part = protocol::decode_part(quant_, base, pkt->part);
    if (!part) {
      ++decode_failures;
      return false;
    }
    auto& parts = pending_[h.seq];
    const uint8_t count = part->header.count;
    parts.push_back(std::move(*part));
    if (parts.size() < count) return false;
    largest_snapshot_bytes = std::max(largest_snapshot_bytes, snapshot_bytes_);
    snapshot_bytes_ = 0;
    auto view = protocol::assemble(std::move(parts));
    pending_.erase(h.seq);
    // The stream is ordered: parts of an earlier snapshot can never complete later.
    if (!view || !pending_.empty()) {
      ++decode_failures;
      pending_.clear();
      return false;
    }
    ++(base ? deltas : full_snapshots);
    latest = std::make_shared<protocol::View>(std::move(*view));
    views_.emplace_back(h.seq, latest);
    while (views_.size() > kKept) views_.pop_front();
    ++snapshots;
    return true;
  }

  size_t snapshot_bytes_ = 0;          // of the snapshot being received
  static constexpr size_t kKept = 32;  // what a browser keeps (SPEC.md §11)
  protocol::Quantization quant_;
  std::map<uint16_t, std::vector<protocol::DecodedPart>> pending_;
  std::deque<std::pair<uint16_t, std::shared_ptr<const protocol::View>>> views_;
};

}  // namespace throng::test
