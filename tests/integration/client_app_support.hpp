#pragma once
// What throng-client's end-to-end tests share: a scratch directory, the client run as a child
// process (bounded), its PNG read back, and the saved snapshot compared with the in-process
// server's truth at the nearest tick.

#include <gtest/gtest.h>

#include <fcntl.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "net_loopback_harness.hpp"
#include "support/child_process.hpp"
#include "throng/render/snapshot_file.hpp"

namespace throng::test {

// A fresh directory per test, removed afterwards.
class ClientAppDir {
public:
  ClientAppDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("throng_client_app_" + std::string(info->test_suite_name()) + "_" + info->name() +
             "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ClientAppDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
};

// Asio opens its sockets without FD_CLOEXEC, so a client forked while an in-process server
// runs would inherit the server's listening sockets and keep its port busy after the server
// is gone (a restart on that port then fails). Everything open is marked close-on-exec first.
inline void close_on_exec_all() {
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    const int fd = std::atoi(entry.path().filename().c_str());
    if (fd <= 2) continue;
    const int flags = ::fcntl(fd, F_GETFD);
    if (flags >= 0) ::fcntl(fd, F_SETFD, flags | FD_CLOEXEC);
  }
}

inline std::unique_ptr<ChildProcess> start_client(const std::vector<std::string>& args,
                                                  const ClientAppDir& dir) {
  close_on_exec_all();
  return std::make_unique<ChildProcess>(THRONG_CLIENT_EXE, args, dir.path());
}

inline ChildResult run_client(const std::vector<std::string>& args, const ClientAppDir& dir,
                              std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
  return start_client(args, dir)->wait(timeout);
}

// BGR, as OpenCV reads it; empty when the file is missing or not an image.
inline cv::Mat read_png(const std::string& path) {
  return cv::imread(path, cv::IMREAD_COLOR);
}

struct Rgb {
  int r = 0, g = 0, b = 0;
};
inline Rgb pixel(const cv::Mat& img, int x, int y) {
  const auto& p = img.at<cv::Vec3b>(y, x);
  return {p[2], p[1], p[0]};
}
// Red as the renderer draws tracked people: red well above green and blue.
inline bool reddish(Rgb c) {
  return c.r > 140 && c.r > c.g + 60 && c.r > c.b + 60;
}
// Some pixel within `radius` of (x, y) satisfies `pred`.
template <class Pred>
bool any_near(const cv::Mat& img, int x, int y, int radius, Pred pred) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = x + dx, py = y + dy;
      if (px < 0 || py < 0 || px >= img.cols || py >= img.rows) continue;
      if (pred(pixel(img, px, py))) return true;
    }
  }
  return false;
}

// Compares a saved snapshot with the server's truth: "" when the ids are the server's and
// every position is within `tolerance_m` of the server's at some snapshot tick near the
// file's (the client draws an interpolated moment between two snapshots), else what differs.
inline std::string differs_from_server(const render::SnapshotFile& f, const SimServer& server,
                                       float tolerance_m, uint32_t search_ticks = 60) {
  std::map<uint32_t, const render::AgentInstance*> saved;
  for (const auto& a : f.agents) saved[a.id] = &a;
  if (saved.size() != f.agents.size()) return "the file holds an id twice";
  std::string best_why = "no server record near tick " + std::to_string(f.tick);
  float best = std::numeric_limits<float>::infinity();
  const uint32_t from = f.tick > search_ticks ? f.tick - search_ticks : 0;
  for (uint32_t tick = from; tick <= f.tick + search_ticks; ++tick) {
    const auto truth = server.truth_at(tick);
    if (truth.empty()) continue;
    if (truth.size() != saved.size()) {
      if (best == std::numeric_limits<float>::infinity()) {
        best_why = "tick " + std::to_string(tick) + ": server has " + std::to_string(truth.size()) +
                   " agents, the file " + std::to_string(saved.size());
      }
      continue;
    }
    float worst = 0;
    std::string why;
    for (const auto& t : truth) {
      const auto it = saved.find(t.id);
      if (it == saved.end()) {
        why = "tick " + std::to_string(tick) + ": agent " + std::to_string(t.id) + " missing";
        worst = std::numeric_limits<float>::infinity();
        break;
      }
      const float d = std::hypot(it->second->x - t.x, it->second->y - t.y);
      if (d > worst) {
        worst = d;
        why = "tick " + std::to_string(tick) + ": agent " + std::to_string(t.id) + " off by " +
              std::to_string(d) + " m";
      }
    }
    if (worst < best) {
      best = worst;
      best_why = why;
    }
  }
  return best <= tolerance_m ? "" : best_why;
}

}  // namespace throng::test
