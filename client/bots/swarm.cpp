#include "swarm.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <memory>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

#include "throng/client/session.hpp"
#include "wander.hpp"

namespace throng::bots {

namespace {

using Clock = std::chrono::steady_clock;
using client::ConnectionState;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

double seconds_since(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Bot {
  std::unique_ptr<client::Session> session;
  bool player = false;
  bool verified = false;
  bool started = false;
  Clock::time_point start_at;
  std::optional<Clock::time_point> first_stream;
  std::optional<Wander> wander;
};

// Which clients decode: `count` of `total`, spread evenly over the indices (players come first,
// so a big enough sample verifies some of each).
std::vector<bool> pick_verified(size_t total, double fraction) {
  std::vector<bool> v(total, false);
  if (total == 0) return v;
  const auto want =
      std::clamp<size_t>(static_cast<size_t>(std::llround(std::clamp(fraction, 0.0, 1.0) *
                                                          static_cast<double>(total))),
                         1, total);
  for (size_t k = 0; k < want; ++k) v[k * total / want] = true;
  return v;
}

}  // namespace

SwarmResult run_swarm(const Options& o) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  const unsigned nthreads = std::max(1u, o.threads);
  std::vector<std::unique_ptr<boost::asio::io_context>> ios;
  std::vector<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> guards;
  std::vector<std::thread> threads;
  for (unsigned i = 0; i < nthreads; ++i) {
    ios.push_back(std::make_unique<boost::asio::io_context>(1));
    guards.push_back(boost::asio::make_work_guard(*ios.back()));
  }
  for (unsigned i = 0; i < nthreads; ++i) threads.emplace_back([io = ios[i].get()] { io->run(); });

  const size_t total = size_t{o.spectators} + o.players;
  const auto verified = pick_verified(total, o.verify_fraction);
  const Clock::time_point t0 = Clock::now();
  const double ramp = std::clamp(o.ramp_seconds, 0.0, o.seconds);
  std::vector<Bot> bots(total);
  for (size_t i = 0; i < total; ++i) {
    Bot& b = bots[i];
    b.player = i < o.players;
    b.verified = verified[i];
    client::ClientConfig cfg;
    cfg.host = o.host;
    cfg.port = o.port;
    cfg.role = b.player ? protocol::Role::Player : protocol::Role::Spectator;
    cfg.name = (b.player ? "bot-player-" : "bot-spectator-") + std::to_string(i);
    cfg.decode = b.verified;
    cfg.interpolate = false;  // bots verify the stream; nobody draws it
    cfg.seed = o.seed * 1'000'003u + i + 1;
    b.session = std::make_unique<client::Session>(*ios[i % nthreads], cfg);
    if (b.player) b.wander.emplace(o.seed * 7'919u + i);
    const double at = total > 1 ? ramp * static_cast<double>(i) / static_cast<double>(total) : 0.0;
    b.start_at =
        t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(at));
  }
  spdlog::info(
      "{} clients ({} players) to {}:{} over {} io thread(s), ramp {:.1f} s, run {:.1f} s, "
      "{} verifying",
      total, o.players, o.host, o.port, nthreads, ramp, o.seconds,
      std::count(verified.begin(), verified.end(), true));

  SwarmResult result;
  const Clock::time_point end =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
  Clock::time_point next_poll = t0, next_log = t0 + std::chrono::seconds(1);
  while (g_stop == 0) {
    const auto now = Clock::now();
    if (now >= end) break;
    for (auto& b : bots) {
      if (!b.started && now >= b.start_at) {
        b.session->start();
        b.started = true;
      }
      if (b.started && b.wander) {
        bool changed = false;
        const auto input = b.wander->at(now, changed);
        if (changed) b.session->set_input(input);
      }
    }
    if (now >= next_poll) {
      next_poll = now + std::chrono::milliseconds(100);
      size_t streaming = 0;
      for (auto& b : bots) {
        if (!b.started) continue;
        const bool s = b.session->state() == ConnectionState::Streaming;
        streaming += s ? 1 : 0;
        if (s && !b.first_stream) b.first_stream = now;
      }
      // The server's stats: any client's copy will do; take the most advanced one.
      for (auto& b : bots) {
        if (!b.first_stream) continue;
        const auto st = b.session->server_stats();
        if (!st) continue;
        if (!result.server.first) result.server.first = st;
        if (!result.server.latest || st->ticks > result.server.latest->ticks)
          result.server.latest = st;
        break;
      }
      if (now >= next_log) {
        next_log = now + std::chrono::seconds(1);
        for (auto& b : bots) b.session->take_age_samples(result.ages_ms);
        spdlog::info("t={:.1f}s streaming {}/{}", seconds_since(t0, now), streaming, total);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto stop_time = Clock::now();
  result.seconds = seconds_since(t0, stop_time);

  for (auto& b : bots) {
    b.session->take_age_samples(result.ages_ms);
    ClientResult r;
    r.player = b.player;
    r.verified = b.verified;
    r.connected = b.first_stream.has_value() || b.session->stats().connects > 0;
    r.streaming_s = b.first_stream ? seconds_since(*b.first_stream, stop_time) : 0.0;
    r.state = b.session->state();
    r.reason = b.session->reason();
    r.has_leader = b.session->leader_id() != protocol::kNoAgent;
    r.stats = b.session->stats();
    result.clients.push_back(std::move(r));
  }

  // Goodbyes go out on the io threads; give them a moment, then stop everything.
  bots.clear();
  for (auto& g : guards) g.reset();
  const auto drain_until = Clock::now() + std::chrono::milliseconds(500);
  for (auto& io : ios) {
    while (!io->stopped() && Clock::now() < drain_until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    io->stop();
  }
  for (auto& t : threads) t.join();
  return result;
}

}  // namespace throng::bots
