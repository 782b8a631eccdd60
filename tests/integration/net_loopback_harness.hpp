#pragma once
// In-process server for the client's integration tests: a small sim::World stepped in real time
// on its own thread, published through WorldBridge and net::Server like throng-server does, and
// remembering, for each snapshot tick, the View it published and the simulator's float
// positions, so a test can compare what a client holds with the truth at the same tick.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

#include "support/scene_builder.hpp"
#include "throng/game/director.hpp"
#include "throng/net/server.hpp"
#include "throng/net/world_bridge.hpp"
#include "throng/protocol/snapshot.hpp"
#include "throng/sim/world.hpp"

namespace throng::test {

// Agents walking laps between the two ends of a walled 30 m × 20 m yard, in groups of 1-3.
inline sim::SceneDesc yard_scene(uint32_t agents) {
  SceneDesc s = walled_scene("yard", {{0, 0}, {30, 20}});
  s.goals = {{"west", Area::make_rect({1, 1}, {4, 19}), {}},
             {"east", Area::make_rect({26, 1}, {29, 19}), {}}};
  s.plans = {make_plan("laps", {0, 1})};
  s.spawners = {make_spawner("all", Area::make_rect({2, 2}, {28, 18}), agents,
                             {{1, 2, 3}, {0.5f, 0.3f, 0.2f}})};
  return s;
}

struct TruthAgent {
  uint32_t id = 0;
  float x = 0, y = 0;
};

class SimServer {
public:
  struct Options {
    uint32_t agents = 200;
    uint16_t port = 0;  // 0: any free port
    uint16_t snapshot_rate = 30;
    bool encrypt = false;
    uint32_t budget_bps = 2'000'000;  // per client
    uint32_t max_clients = 2000;
    uint16_t first_snapshot_seq = 0;
  };

  // Null (and `error` set) if the world or the server cannot start.
  static std::unique_ptr<SimServer> start(const Options& o, std::string& error) {
    auto world = game::Director::create(yard_scene(o.agents), game::DirectorOptions{1});
    if (!world) {
      error = world.error().message;
      return nullptr;
    }
    std::unique_ptr<SimServer> s(new SimServer(std::move(*world)));
    net::ServerConfig cfg;
    cfg.port = o.port;
    cfg.snapshot_rate = o.snapshot_rate;
    cfg.encrypt = o.encrypt;
    cfg.budget_bps = o.budget_bps;
    cfg.max_clients = o.max_clients;
    cfg.first_snapshot_seq = o.first_snapshot_seq;
    auto server = net::Server::start(cfg, net::describe_scene(s->world_.scene()), s->quant_);
    if (!server) {
      error = server.error().message;
      return nullptr;
    }
    s->server_ = std::move(*server);
    s->ticks_per_snapshot_ = std::max<uint32_t>(1, s->quant_.tick_rate / o.snapshot_rate);
    s->thread_ = std::thread([p = s.get()] { p->run(); });
    return s;
  }

  ~SimServer() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    server_.reset();  // Bye(ShuttingDown) to every client, sockets closed
  }
  SimServer(const SimServer&) = delete;
  SimServer& operator=(const SimServer&) = delete;

  [[nodiscard]] uint16_t port() const { return server_->port(); }
  [[nodiscard]] const protocol::Quantization& quantization() const { return quant_; }
  [[nodiscard]] uint32_t ticks_per_snapshot() const { return ticks_per_snapshot_; }
  net::Server& server() { return *server_; }

  [[nodiscard]] protocol::ViewPtr view_at(uint32_t tick) const {
    std::lock_guard lock(mu_);
    const auto it = records_.find(tick);
    return it == records_.end() ? nullptr : it->second.view;
  }
  [[nodiscard]] std::vector<TruthAgent> truth_at(uint32_t tick) const {
    std::lock_guard lock(mu_);
    const auto it = records_.find(tick);
    return it == records_.end() ? std::vector<TruthAgent>{} : it->second.truth;
  }
  [[nodiscard]] std::optional<uint32_t> latest_tick() const {
    std::lock_guard lock(mu_);
    if (records_.empty()) return std::nullopt;
    return records_.rbegin()->first;
  }

private:
  struct Record {
    protocol::ViewPtr view;
    std::vector<TruthAgent> truth;  // sorted by id
  };
  static constexpr size_t kKeepRecords = 600;  // 20 s of snapshots at 30 Hz

  explicit SimServer(std::unique_ptr<game::Director> director)
      : director_(std::move(director)),
        world_(director_->world()),
        quant_(net::quantization_for(world_.scene())) {}

  void run() {
    using Clock = std::chrono::steady_clock;
    const auto dt = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(world_.scene().sim.dt));
    auto deadline = Clock::now();
    while (!stop_) {
      const auto start = Clock::now();
      const bool late = start - deadline > dt / 4;
      director_->tick(server_->take_commands(), {});
      game::Outbox out = director_->take_outbox();
      for (const auto& e : out.events) server_->publish_event(e);
      for (const auto& [session, r] : out.results) server_->send_operator_result(session, r);
      for (const auto& [session, wire] : out.leaders) server_->assign_leader(session, wire);
      if (director_->wire_tick() % ticks_per_snapshot_ == 0) publish();
      server_->record_tick(std::chrono::duration<double, std::milli>(Clock::now() - start).count(),
                           late);
      deadline += dt;
      const auto now = Clock::now();
      if (now - deadline > 5 * dt) deadline = now;  // far behind (a sanitizer): do not spiral
      std::this_thread::sleep_until(deadline);
    }
  }

  void publish() {
    auto view = director_->snapshot();
    Record r;
    r.view = view;
    const auto px = world_.pos_x(), py = world_.pos_y();
    r.truth.reserve(world_.size());
    for (size_t i = 0; i < world_.size(); ++i)
      r.truth.push_back({director_->bridge().wire_id(world_.id_at(i)), px[i], py[i]});
    std::sort(r.truth.begin(), r.truth.end(),
              [](const TruthAgent& a, const TruthAgent& b) { return a.id < b.id; });
    const uint32_t tick = view->tick;
    {
      std::lock_guard lock(mu_);
      records_[tick] = std::move(r);
      while (records_.size() > kKeepRecords) records_.erase(records_.begin());
    }
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(
        std::chrono::system_clock::now().time_since_epoch());
    server_->publish(net::Frame{tick, static_cast<uint64_t>(us.count()), std::move(view)});
  }

  std::unique_ptr<game::Director> director_;
  sim::World& world_;
  protocol::Quantization quant_;
  std::unique_ptr<net::Server> server_;
  uint32_t ticks_per_snapshot_ = 2;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mu_;
  std::map<uint32_t, Record> records_;
};

// Runs an io_context on its own thread until destroyed.
class IoThread {
public:
  IoThread() : guard_(boost::asio::make_work_guard(io_)), thread_([this] { io_.run(); }) {}
  ~IoThread() { stop(); }
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;
  boost::asio::io_context& io() { return io_; }
  // Lets posted work (Sessions' teardown) finish, then stops the thread.
  void stop() {
    if (!thread_.joinable()) return;
    guard_.reset();
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (!io_.stopped() && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    io_.stop();
    thread_.join();
  }

private:
  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard_;
  std::thread thread_;
};

// Polls `pred` every few milliseconds until it holds or `timeout` passes.
template <class Pred>
bool wait_until(Pred pred, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace throng::test
