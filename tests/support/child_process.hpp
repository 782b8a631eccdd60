#pragma once
// A child process for end-to-end tests: the real throng-server or throng-vision, started in a
// directory of the test's own, its stdout and stderr read through one pipe, every wait bounded
// (a hung child fails the test, it never hangs it), killed in the destructor if still running.
// Also the two things such tests read from a server: the ports it logs, and a tiny HTTP GET.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace throng::test {

namespace child_detail {
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
}  // namespace child_detail

struct ChildResult {
  int exit_code = -1;   // valid when exited
  bool exited = false;  // false: killed by a signal (ours after a timeout, or a crash)
  int term_signal = 0;
  bool timed_out = false;
  std::string output;  // stdout and stderr, interleaved
};

class ChildProcess {
public:
  using Clock = child_detail::Clock;

  ChildProcess(const std::string& exe, const std::vector<std::string>& args,
               const std::filesystem::path& cwd) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    // argv before fork: after fork only async-signal-safe calls are allowed.
    std::vector<std::string> all{exe};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string dir = cwd.string();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      dup2(fds[1], STDERR_FILENO);
      if (chdir(dir.c_str()) != 0) _exit(126);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(fds[1]);
    fd_ = fds[0];
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }

  // Reads what is there until `until` or EOF; true on EOF.
  bool read_until(Clock::time_point until) {
    using namespace child_detail;
    while (fd_ >= 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
      if (left.count() <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      const int ready = poll(&p, 1, static_cast<int>(left.count()));
      if (ready == 0) return false;
      if (ready < 0 && errno == EINTR) continue;
      char buf[4096];
      const ssize_t n = ready > 0 ? read(fd_, buf, sizeof buf) : -1;
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        close(fd_);
        fd_ = -1;
        break;
      }
      output_.append(buf, static_cast<size_t>(n));
    }
    return true;
  }
  // Reads without waiting (keeps the pipe from filling while a test does other things).
  void drain() { read_until(Clock::now() + std::chrono::milliseconds(1)); }

  // Reads until `needle` is in the output (true), EOF or `until`.
  bool wait_for_output(const std::string& needle, Clock::time_point until) {
    using namespace child_detail;
    while (output_.find(needle) == std::string::npos) {
      if (fd_ < 0 || Clock::now() >= until) return false;
      read_until(std::min(until, Clock::now() + 50ms));
    }
    return true;
  }

  void send_signal(int sig) const { kill(pid_, sig); }
  [[nodiscard]] const std::string& output() const { return output_; }

  // Waits for the exit, killing the child once `timeout` has passed.
  ChildResult wait(std::chrono::milliseconds timeout) {
    using namespace child_detail;
    ChildResult r;
    const auto until = Clock::now() + timeout;
    if (!read_until(until)) {
      r.timed_out = true;
      kill(pid_, SIGKILL);
    }
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (Clock::now() > until + 5s) {
        r.timed_out = true;
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(10ms);
    }
    reaped_ = true;
    r.exited = WIFEXITED(status);
    if (r.exited) r.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.term_signal = WTERMSIG(status);
    r.output = output_;
    return r;
  }

  // SIGKILL now and reap: a camera host losing power.
  void kill_now() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      reaped_ = true;
    }
  }

private:
  pid_t pid_ = -1;
  int fd_ = -1;
  bool reaped_ = false;
  std::string output_;
};

// The port after "<prefix>ADDR:" in a log, e.g. prefix "http listening on " or "listening on "
// (for the latter the line must end in "(tcp+udp)..."); nullopt if not there.
inline std::optional<uint16_t> logged_port(const std::string& output, const std::string& prefix,
                                           const std::string& must_follow = {}) {
  for (size_t at = output.find(prefix); at != std::string::npos; at = output.find(prefix, at + 1)) {
    const size_t eol = output.find('\n', at);
    const std::string line = output.substr(at, eol == std::string::npos ? eol : eol - at);
    if (!must_follow.empty() && line.find(must_follow) == std::string::npos) continue;
    const size_t colon = line.find(':', prefix.size());
    if (colon == std::string::npos) continue;
    const long port = std::strtol(line.c_str() + colon + 1, nullptr, 10);
    if (port > 0 && port < 65536) return static_cast<uint16_t>(port);
  }
  return std::nullopt;
}

struct HttpReply {
  int status = 0;  // 0: no answer
  std::string body;
};

// GET path from 127.0.0.1:port with HTTP/1.0 semantics (Connection: close, read to EOF),
// bounded by `timeout` in all.
inline HttpReply http_get(uint16_t port, const std::string& path,
                          std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
  HttpReply reply;
  const auto until = child_detail::Clock::now() + timeout;
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return reply;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  std::string raw;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) {
    const std::string request =
        "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) ==
        static_cast<ssize_t>(request.size())) {
      for (;;) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            until - child_detail::Clock::now());
        if (left.count() <= 0) break;
        pollfd p{fd, POLLIN, 0};
        const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
        if (ready < 0 && errno == EINTR) continue;
        if (ready <= 0) break;
        char buf[8192];
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        raw.append(buf, static_cast<size_t>(n));
      }
    }
  }
  ::close(fd);
  const size_t head_end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.", 0) != 0 || head_end == std::string::npos) return reply;
  reply.status = std::atoi(raw.c_str() + raw.find(' ') + 1);
  reply.body = raw.substr(head_end + 4);
  return reply;
}

// The value of the sample line `series` (e.g. `throng_agents{kind="tracked"}`) in Prometheus
// text, or nullopt when the series is not there.
inline std::optional<double> metric_value(const std::string& text, const std::string& series) {
  for (size_t at = text.find(series); at != std::string::npos; at = text.find(series, at + 1)) {
    const bool line_start = at == 0 || text[at - 1] == '\n';
    if (!line_start || at + series.size() >= text.size() || text[at + series.size()] != ' ') {
      continue;
    }
    return std::strtod(text.c_str() + at + series.size() + 1, nullptr);
  }
  return std::nullopt;
}

}  // namespace throng::test
