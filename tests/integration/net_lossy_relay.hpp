#pragma once
// A UDP relay for tests: the client sends to the relay's port (ClientConfig::udp_port_override),
// the relay forwards to the server from its own socket and back. While lossy it drops,
// duplicates and delays (so reorders) datagrams independently in both directions.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/steady_timer.hpp>

namespace throng::test {

struct LossModel {
  double drop = 0.20;
  double duplicate = 0.05;
  double max_delay_ms = 40.0;  // uniform extra delay in [0, max]: reorders within that window
};

class LossyRelay {
public:
  using udp = boost::asio::ip::udp;

  LossyRelay(uint16_t server_port, const LossModel& model, uint64_t seed)
      : model_(model),
        rng_(seed),
        front_(io_, udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0)),
        back_(io_, udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0)),
        guard_(boost::asio::make_work_guard(io_)) {
    back_.connect(udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), server_port));
    receive_front();
    receive_back();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~LossyRelay() {
    io_.stop();
    thread_.join();
  }
  LossyRelay(const LossyRelay&) = delete;
  LossyRelay& operator=(const LossyRelay&) = delete;

  [[nodiscard]] uint16_t port() const { return front_.local_endpoint().port(); }
  void set_lossy(bool on) { lossy_ = on; }

  struct Counts {
    uint64_t forwarded = 0, dropped = 0, duplicated = 0;
  };
  [[nodiscard]] Counts counts() const {
    return {forwarded_.load(), dropped_.load(), duplicated_.load()};
  }

private:
  using Buffer = std::shared_ptr<std::vector<uint8_t>>;

  void receive_front() {
    front_.async_receive_from(boost::asio::buffer(front_buf_), client_from_,
                              [this](const boost::system::error_code& ec, size_t n) {
                                if (ec == boost::asio::error::operation_aborted) return;
                                if (!ec) {
                                  client_ = client_from_;
                                  relay(front_buf_.data(), n, true);
                                }
                                receive_front();
                              });
  }
  void receive_back() {
    back_.async_receive(boost::asio::buffer(back_buf_),
                        [this](const boost::system::error_code& ec, size_t n) {
                          if (ec == boost::asio::error::operation_aborted) return;
                          if (!ec && client_) relay(back_buf_.data(), n, false);
                          receive_back();
                        });
  }

  // Runs on the relay's thread only.
  void relay(const uint8_t* data, size_t n, bool to_server) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (!lossy_) {
      send(std::make_shared<std::vector<uint8_t>>(data, data + n), to_server, 0.0);
      return;
    }
    if (unit(rng_) < model_.drop) {
      ++dropped_;
      return;
    }
    auto copy = std::make_shared<std::vector<uint8_t>>(data, data + n);
    send(copy, to_server, unit(rng_) * model_.max_delay_ms);
    if (unit(rng_) < model_.duplicate) {
      ++duplicated_;
      send(copy, to_server, unit(rng_) * model_.max_delay_ms);
    }
  }

  void send(const Buffer& b, bool to_server, double delay_ms) {
    ++forwarded_;
    auto go = [this, b, to_server] {
      boost::system::error_code ec;
      if (to_server) {
        back_.send(boost::asio::buffer(*b), 0, ec);
      } else if (client_) {
        front_.send_to(boost::asio::buffer(*b), *client_, 0, ec);
      }
    };
    if (delay_ms <= 0) {
      go();
      return;
    }
    auto timer = std::make_shared<boost::asio::steady_timer>(io_);
    timer->expires_after(std::chrono::microseconds(static_cast<int64_t>(delay_ms * 1000)));
    timer->async_wait([timer, go](const boost::system::error_code& ec) {
      if (!ec) go();
    });
  }

  LossModel model_;
  std::mt19937_64 rng_;
  boost::asio::io_context io_;
  udp::socket front_, back_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard_;
  std::thread thread_;
  std::atomic<bool> lossy_{true};
  std::array<uint8_t, 2048> front_buf_{}, back_buf_{};
  udp::endpoint client_from_;
  std::optional<udp::endpoint> client_;
  std::atomic<uint64_t> forwarded_{0}, dropped_{0}, duplicated_{0};
};

}  // namespace throng::test
