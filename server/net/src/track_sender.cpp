// TrackSender: one TCP connection at a time, driven as a small state machine on its own
// io_context thread: resolve → connect → Hello → Welcome → track sets; any failure closes the
// socket and waits (backoff) before the next attempt. Every asynchronous handler carries the
// attempt's generation, so one from an abandoned attempt finds it stale and does nothing.

#include "throng/net/track_sender.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>

namespace throng::net {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

sim::Status bad_option(const std::string& what) {
  return sim::Status::error(sim::ErrorCode::InvalidArgument, "track sender: " + what);
}

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

}  // namespace

struct TrackSender::Impl {
  enum class Phase : uint8_t { Connecting, AwaitingWelcome, Ready, Waiting, Stopped };

  explicit Impl(TrackSenderOptions o)
      : options(std::move(o)),
        work(asio::make_work_guard(io)),
        resolver(io),
        socket(io),
        timer(io),
        backoff_s(options.backoff_min_s) {}

  // ---- network thread ----

  void attempt() {
    if (phase == Phase::Stopped) return;
    const uint64_t gen = ++generation;
    phase = Phase::Connecting;
    parser = protocol::FrameParser();
    writing = false;
    timer.expires_after(seconds(options.handshake_timeout_s));
    timer.async_wait([this, gen](boost::system::error_code ec) {
      if (ec || gen != generation) return;
      if (phase == Phase::Connecting || phase == Phase::AwaitingWelcome) {
        fail("no Welcome from " + where() + " within " +
             std::to_string(options.handshake_timeout_s) + " s");
      }
    });
    resolver.async_resolve(
        options.host, std::to_string(options.port),
        [this, gen](boost::system::error_code ec, const tcp::resolver::results_type& results) {
          if (gen != generation || phase == Phase::Stopped) return;
          if (ec) return fail("cannot resolve " + options.host + ": " + ec.message());
          asio::async_connect(
              socket, results, [this, gen](boost::system::error_code cec, const tcp::endpoint&) {
                if (gen != generation || phase == Phase::Stopped) return;
                if (cec) return fail("cannot connect to " + where() + ": " + cec.message());
                on_connected(gen);
              });
        });
  }

  void on_connected(uint64_t gen) {
    phase = Phase::AwaitingWelcome;
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    protocol::Hello hello;
    hello.role = protocol::Role::Vision;
    hello.name = options.name;
    hello.credentials = options.secret;
    hello_bytes = protocol::encode_frame(hello);
    asio::async_write(socket, asio::buffer(hello_bytes),
                      [this, gen](boost::system::error_code ec, size_t) {
                        if (gen != generation || phase == Phase::Stopped) return;
                        if (ec) fail("cannot send Hello to " + where() + ": " + ec.message());
                      });
    read(gen);
  }

  void read(uint64_t gen) {
    socket.async_read_some(asio::buffer(read_buf), [this, gen](boost::system::error_code ec,
                                                               size_t n) {
      if (gen != generation || phase == Phase::Stopped) return;
      if (ec) {
        return fail(ec == asio::error::eof ? "the server at " + where() + " closed the connection"
                                           : "connection to " + where() + " lost: " + ec.message());
      }
      parser.feed(std::span<const uint8_t>(read_buf.data(), n));
      while (auto m = parser.next()) {
        if (!*m) continue;  // a bad frame from the server: skipped (its length was fine)
        on_message(std::move(**m));
        if (gen != generation || phase == Phase::Stopped) return;  // the message ended it
      }
      if (parser.broken()) return fail("oversized frame from " + where());
      read(gen);
    });
  }

  void on_message(protocol::ControlMessage m) {
    if (const auto* w = std::get_if<protocol::Welcome>(&m)) {
      if (phase != Phase::AwaitingWelcome) return;
      phase = Phase::Ready;
      timer.cancel();
      backoff_s = options.backoff_min_s;
      {
        const std::lock_guard lock(mutex);
        status.connected = true;
        status.session_id = w->session_id;
        if (status.welcomes > 0) ++status.reconnects;
        ++status.welcomes;
      }
      flush();
    } else if (const auto* r = std::get_if<protocol::Reject>(&m)) {
      const bool final = r->code == protocol::RejectCode::BadCredentials ||
                         r->code == protocol::RejectCode::VersionMismatch;
      const std::string text = "server " + where() + " refused: " + r->reason;
      if (!final) return fail(text);
      close_socket();
      phase = Phase::Stopped;
      timer.cancel();
      const std::lock_guard lock(mutex);
      status.connected = false;
      status.fatal = true;
      status.session_id = 0;
      ++status.failed_attempts;
      status.last_error = text;
      pending.reset();
    } else if (const auto* b = std::get_if<protocol::Bye>(&m)) {
      fail("server " + where() + " said goodbye: " + b->text);
    } else if (const auto* c = std::get_if<protocol::OperatorCommand>(&m)) {
      // Before its Welcome the server has not taken our credentials: it commands nothing yet.
      if (phase != Phase::Ready) return;
      {
        const std::lock_guard lock(mutex);
        ++status.commands;
      }
      if (options.on_command) options.on_command(*c);
    }
    // Events and ServerStats are for viewers: a vision process has no use for them.
  }

  void flush() {
    flush_posted.store(false);
    if (phase != Phase::Ready || writing) return;
    std::optional<protocol::TrackSet> next;
    {
      const std::lock_guard lock(mutex);
      next.swap(pending);
    }
    if (!next) return;
    write_bytes = protocol::encode_frame(*next);
    writing = true;
    const uint64_t gen = generation;
    asio::async_write(socket, asio::buffer(write_bytes),
                      [this, gen](boost::system::error_code ec, size_t) {
                        if (gen != generation || phase == Phase::Stopped) return;
                        writing = false;
                        if (ec) return fail("cannot send to " + where() + ": " + ec.message());
                        {
                          const std::lock_guard lock(mutex);
                          ++status.sent;
                        }
                        flush();
                      });
  }

  void fail(const std::string& why) {
    if (phase == Phase::Stopped) return;
    const bool was_ready = phase == Phase::Ready;
    ++generation;  // whatever is still in flight for this attempt is stale now
    close_socket();
    writing = false;
    {
      const std::lock_guard lock(mutex);
      status.connected = false;
      status.session_id = 0;
      if (!was_ready) ++status.failed_attempts;
      status.last_error = why;
    }
    phase = Phase::Waiting;
    const uint64_t gen = generation;
    timer.expires_after(seconds(backoff_s));
    backoff_s = std::min(backoff_s * 2, options.backoff_max_s);
    timer.async_wait([this, gen](boost::system::error_code ec) {
      if (ec || gen != generation) return;
      attempt();
    });
  }

  void close_socket() {
    boost::system::error_code ignored;
    resolver.cancel();
    socket.close(ignored);
  }

  void shut_down() {
    if (phase == Phase::Ready && !writing) {
      // A goodbye if it fits in the socket buffer at once; never wait for a stuck server.
      const auto bye = protocol::encode_frame(protocol::Bye{protocol::ByeReason::Normal, "bye"});
      boost::system::error_code ec;
      socket.non_blocking(true, ec);
      if (!ec) socket.write_some(asio::buffer(bye), ec);
    }
    phase = Phase::Stopped;
    ++generation;
    timer.cancel();
    close_socket();
    work.reset();
    {
      const std::lock_guard lock(mutex);
      status.connected = false;
      status.session_id = 0;
    }
    io.stop();
  }

  [[nodiscard]] std::string where() const {
    return options.host + ":" + std::to_string(options.port);
  }

  TrackSenderOptions options;
  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> work;
  tcp::resolver resolver;
  tcp::socket socket;
  asio::steady_timer timer;  // the handshake deadline, then the backoff wait
  std::thread thread;

  // Network thread only.
  Phase phase = Phase::Connecting;
  uint64_t generation = 0;
  double backoff_s;
  protocol::FrameParser parser;
  std::array<uint8_t, 16 * 1024> read_buf{};
  std::vector<uint8_t> hello_bytes, write_bytes;
  bool writing = false;

  // Shared with callers of send() and status().
  mutable std::mutex mutex;
  std::optional<protocol::TrackSet> pending;  // at most one set waits
  TrackSenderStatus status;
  std::atomic<bool> flush_posted{false};  // one flush in the queue at a time: bounded posts
  std::atomic<bool> stopped{false};
};

sim::Result<std::unique_ptr<TrackSender>> TrackSender::start(TrackSenderOptions options) {
  if (options.host.empty()) return bad_option("no server host");
  if (options.port == 0) return bad_option("server port 0");
  const auto sane = [](double s) { return std::isfinite(s) && s > 0 && s < 3600; };
  if (!sane(options.backoff_min_s) || !sane(options.backoff_max_s) ||
      options.backoff_max_s < options.backoff_min_s || !sane(options.handshake_timeout_s)) {
    return bad_option("backoff and timeout must be positive seconds, min ≤ max");
  }
  auto impl = std::make_unique<Impl>(std::move(options));
  Impl& m = *impl;
  asio::post(m.io, [&m] { m.attempt(); });
  m.thread = std::thread([&m] { m.io.run(); });
  return std::unique_ptr<TrackSender>(new TrackSender(std::move(impl)));
}

TrackSender::TrackSender(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

TrackSender::~TrackSender() {
  stop();
}

void TrackSender::send(protocol::TrackSet tracks) {
  Impl& m = *impl_;
  {
    const std::lock_guard lock(m.mutex);
    if (m.stopped.load() || m.status.fatal) {
      ++m.status.coalesced;  // nobody will ever write it
      return;
    }
    if (m.pending) ++m.status.coalesced;
    m.pending = std::move(tracks);
  }
  if (!m.flush_posted.exchange(true)) asio::post(m.io, [&m] { m.flush(); });
}

TrackSenderStatus TrackSender::status() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->status;
}

void TrackSender::stop() {
  Impl& m = *impl_;
  if (m.stopped.exchange(true)) return;
  asio::post(m.io, [&m] { m.shut_down(); });
  if (m.thread.joinable()) m.thread.join();
}

}  // namespace throng::net
