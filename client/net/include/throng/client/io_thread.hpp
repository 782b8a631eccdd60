#pragma once
// The io_context a Session runs on, on a thread of its own (the Session's rule: one thread).
// Destroy it after the Session: the Session's posted teardown (Bye, Disconnect) still goes
// out, for at most `drain`, before the context is stopped and the thread joined.

#include <chrono>
#include <thread>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

namespace throng::client {

class IoThread {
public:
  explicit IoThread(std::chrono::milliseconds drain = std::chrono::seconds(2)) : drain_(drain) {}
  ~IoThread() {
    guard_.reset();
    const auto until = std::chrono::steady_clock::now() + drain_;
    while (!io_.stopped() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    io_.stop();
    thread_.join();
  }
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

  boost::asio::io_context& context() { return io_; }

private:
  std::chrono::milliseconds drain_;
  boost::asio::io_context io_{1};
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard_ =
      boost::asio::make_work_guard(io_);
  std::thread thread_{[this] { io_.run(); }};
};

}  // namespace throng::client
