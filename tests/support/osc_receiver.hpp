#pragma once
// liblo as the tests' OSC decoder and receiver. OscDecoder hands raw bytes to
// lo_server_dispatch_data (liblo's own parser: a malformed bundle or message is an error
// there, not here) and records what its handlers saw; OscReceiver reads datagrams off a
// liblo UDP server's socket (port chosen by liblo) so every datagram's size is known, then
// decodes each one the same way.

#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <lo/lo.h>

namespace throng::test {

struct OscMessage {
  std::string path;
  std::string types;  // without the ','
  // i, f, s; uint64_t for a 't' (TUIO 2.0's frame time)
  std::vector<std::variant<int32_t, float, std::string, uint64_t>> args;
  [[nodiscard]] int32_t i(size_t k) const { return std::get<int32_t>(args.at(k)); }
  [[nodiscard]] float f(size_t k) const { return std::get<float>(args.at(k)); }
  [[nodiscard]] const std::string& s(size_t k) const { return std::get<std::string>(args.at(k)); }
  [[nodiscard]] uint64_t t(size_t k) const { return std::get<uint64_t>(args.at(k)); }
};

struct OscDatagram {
  size_t bytes = 0;
  bool bundle = false;
  bool decoded = false;  // liblo accepted all of it
  std::vector<OscMessage> messages;
};

class OscDecoder {
public:
  // port: "" lets liblo choose.
  explicit OscDecoder(const std::string& port = "") {
    server_ = lo_server_new_with_proto(port.empty() ? nullptr : port.c_str(), LO_UDP,
                                       &OscDecoder::on_error);
    if (server_ == nullptr) throw std::runtime_error("liblo: no server");
    lo_server_add_method(server_, nullptr, nullptr, &OscDecoder::on_message, this);
    lo_server_add_bundle_handlers(server_, &OscDecoder::on_bundle_start, &OscDecoder::on_bundle_end,
                                  this);
  }
  ~OscDecoder() { lo_server_free(server_); }
  OscDecoder(const OscDecoder&) = delete;
  OscDecoder& operator=(const OscDecoder&) = delete;

  OscDatagram decode(std::vector<uint8_t> bytes) {
    current_ = OscDatagram{};
    current_.bytes = bytes.size();
    const int used = lo_server_dispatch_data(server_, bytes.data(), bytes.size());
    current_.decoded = used == static_cast<int>(bytes.size());
    return current_;
  }

  [[nodiscard]] lo_server server() const { return server_; }

private:
  static void on_error(int num, const char* msg, const char* where) {
    (void)num;
    (void)msg;
    (void)where;
  }
  static int on_message(const char* path, const char* types, lo_arg** argv, int argc, lo_message,
                        void* user) {
    auto* self = static_cast<OscDecoder*>(user);
    OscMessage m;
    m.path = path;
    m.types = types;
    for (int k = 0; k < argc; ++k) {
      switch (types[k]) {
        // liblo's argv point into the message, 4-byte aligned; lo_arg wants 8 (it holds
        // doubles): read the bytes, not the union's members.
        case 'i': {
          int32_t v = 0;
          std::memcpy(&v, argv[k], sizeof v);
          m.args.emplace_back(v);
          break;
        }
        case 'f': {
          float v = 0;
          std::memcpy(&v, argv[k], sizeof v);
          m.args.emplace_back(v);
          break;
        }
        case 's':
          m.args.emplace_back(std::string(reinterpret_cast<const char*>(argv[k])));
          break;
        case 't': {  // liblo hands a lo_timetag in host order
          lo_timetag tt{};
          std::memcpy(&tt, argv[k], sizeof tt);
          m.args.emplace_back((uint64_t{tt.sec} << 32) | tt.frac);
          break;
        }
        default:
          m.args.emplace_back(std::string("<type ") + types[k] + ">");
          break;
      }
    }
    self->current_.messages.push_back(std::move(m));
    return 0;
  }
  static int on_bundle_start(lo_timetag, void* user) {
    static_cast<OscDecoder*>(user)->current_.bundle = true;
    return 0;
  }
  static int on_bundle_end(void*) { return 0; }

  lo_server server_ = nullptr;
  OscDatagram current_;
};

// A UDP receiver (liblo picks the port unless told one); reads raw datagrams, decodes with
// liblo. A thread of its own reads the socket all the time, emptying it on each wake-up, so a
// large frame (5,000 agents: ~430 kB in ~110 datagrams) is not lost to a receive buffer the
// kernel caps (net.core.rmem_max is 208 KiB by default) while the test waits for the sender.
class OscReceiver {
public:
  explicit OscReceiver(int port = 0)
      : decoder_(port > 0 ? std::to_string(port) : std::string()),
        fd_(lo_server_get_socket_fd(decoder_.server())) {
    port_ = lo_server_get_port(decoder_.server());
    int size = 8 << 20;  // as much as the kernel allows (capped by net.core.rmem_max)
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
    socklen_t len = sizeof size;
    if (getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &size, &len) == 0) {
      rcvbuf_ = static_cast<size_t>(size) / 2;  // Linux reports twice what it counts as data
    }
    reader_ = std::thread([this] { read_loop(); });
  }
  ~OscReceiver() {
    stop_ = true;
    reader_.join();
  }
  OscReceiver(const OscReceiver&) = delete;
  OscReceiver& operator=(const OscReceiver&) = delete;
  [[nodiscard]] int port() const { return port_; }
  // The receive buffer the kernel granted, in bytes of data (about).
  [[nodiscard]] size_t receive_buffer() const { return rcvbuf_; }

  // Every datagram received so far and arriving until `quiet` passes with nothing new, or
  // `limit` passes.
  std::vector<OscDatagram> drain(std::chrono::milliseconds quiet,
                                 std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    using Clock = std::chrono::steady_clock;
    std::vector<OscDatagram> out;
    const auto until = Clock::now() + limit;
    while (Clock::now() < until) {
      std::vector<std::vector<uint8_t>> got;
      {
        std::unique_lock lock(mutex_);
        arrived_.wait_for(lock, quiet, [&] { return !queue_.empty(); });
        got.swap(queue_);
      }
      if (got.empty()) break;
      for (auto& bytes : got) out.push_back(decoder_.decode(std::move(bytes)));
    }
    return out;
  }

private:
  void read_loop() {
    std::vector<uint8_t> buf(65536);
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      std::vector<std::vector<uint8_t>> got;
      // Everything queued now, not one datagram per wake-up: bounded by the buffer's content.
      for (int k = 0; k < 4096; ++k) {
        const ssize_t n = recv(fd_, buf.data(), buf.size(), MSG_DONTWAIT);
        if (n < 0) break;
        got.emplace_back(buf.begin(), buf.begin() + n);
      }
      if (got.empty()) continue;
      {
        const std::lock_guard lock(mutex_);
        for (auto& g : got) queue_.push_back(std::move(g));
      }
      arrived_.notify_one();
    }
  }

  OscDecoder decoder_;  // the test's thread only: liblo's parser keeps state
  int fd_ = -1;
  int port_ = 0;
  size_t rcvbuf_ = 0;
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<std::vector<uint8_t>> queue_;
  std::atomic<bool> stop_{false};
  std::thread reader_;  // last: starts once the rest is built
};

}  // namespace throng::test
