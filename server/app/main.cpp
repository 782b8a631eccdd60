// throng-server: loads a scene and runs the crowd simulation at the scene's fixed rate.
//
// Real time means one tick per scene.sim.dt of wall time, scheduled on a fixed grid of
// deadlines (start + n * dt) so that rounding in sleeps never accumulates into drift. When the
// simulation falls behind it catches up with back-to-back ticks, but only a few in a row: a
// machine that cannot keep up would otherwise run ever longer bursts and never recover (the
// "spiral of death"). Past that bound the remaining backlog is dropped and counted.
//
// Network (docs/networking.md): unless --no-net, the server listens on --bind (default
// 127.0.0.1) at --port (default 7777; 0 picks a free one) for TCP and UDP alike, and logs
// "listening on ADDR:PORT (tcp+udp)". The network runs on its own thread, each camera on its
// own (vision runs asynchronously from the simulation). Each tick this loop takes the clients'
// commands and the newest track set of every camera (local, or remote throng-vision
// processes), hands them to the director (server/game: fusion, teams, game rules, the world's
// step unless an operator paused it), records them (--record), and on snapshot ticks hands the
// network one quantized view of the world. An operator's command for the cameras
// (relearn-background) is answered before the tick (camera_commands.hpp): the director owns no
// camera. Nothing here waits on a socket or a camera.
//
// --replay FILE runs a recording instead: the same inputs, tick by tick, with no network and
// no camera, checking the world's state hash after every tick (docs/game.md).
//
// --tuio HOST:PORT[,…] sends the people (and --tuio-agents N virtual agents) as TUIO 1.1 and
// the show's events as OSC to installation tools, from a thread of its own (docs/tuio.md).
// --tuio-in [HOST:]PORT takes people from external trackers' TUIO cursors: each tracker is a
// camera for fusion, read on a thread of its own and collected here with the other cameras.
//
// All logging goes to stderr (spdlog), which keeps stdout free for machine-readable output.
//
// Exit codes: 0 done or stopped by SIGINT/SIGTERM, 2 scene not loadable, 3 world not
// creatable, 4 network, HTTP or TUIO not startable (port in use, bad --bind address, snapshot
// rate that does not divide the tick rate, a --tuio destination that does not parse or
// resolve, a --tuio-in address that does not parse or bind), 5 a camera that can never work
// (malformed source URI, missing or broken camera file or vision config), 6 a replay that
// diverged from its recording or a recording that cannot be read or written, 1 unexpected
// exception; bad command lines exit with CLI11's codes.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "camera_commands.hpp"
#include "metrics_runtime.hpp"
#include "net_runtime.hpp"
#include "spectator_runtime.hpp"
#include "throng/game/director.hpp"
#include "throng/game/trajectories.hpp"
#include "throng/paths/content_dir.hpp"
#include "throng/record/recording.hpp"
#include "throng/scene/scene_loader.hpp"
#include "throng/sim/scene.hpp"
#include "throng/sim/status.hpp"
#include "throng/sim/world.hpp"
#include "tuio_input.hpp"
#include "tuio_runtime.hpp"
#include "vision_runtime.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using throng::game::Director;
using throng::sim::SceneDesc;
using throng::sim::SimBackend;
using throng::sim::TickProfile;
using throng::sim::World;

constexpr int kExitOk = 0;
constexpr int kExitUnexpected = 1;
constexpr int kExitSceneError = 2;
constexpr int kExitWorldError = 3;
constexpr int kExitNetError = 4;
constexpr int kExitVisionError = 5;
constexpr int kExitReplayError = 6;

// Back-to-back ticks allowed before the backlog is dropped: enough to absorb a hiccup (a page
// fault, a descheduled thread) without a visible jump, few enough to bound the catch-up time.
constexpr int kMaxCatchUpTicks = 5;

// A tick that starts later than this fraction of a period after its deadline counts as late.
// Waking from sleep_until always costs some microseconds; that is jitter, not lateness.
constexpr double kLateToleranceTicks = 0.25;

struct Options {
  std::string scene = "content/scenes/plaza.json";
  uint64_t ticks = 0;    // 0: no limit
  double seconds = 0.0;  // wall-clock limit; 0: no limit
  bool as_fast_as_possible = false;
  unsigned threads = 0;             // 0: hardware threads
  std::string sim_backend = "cpu";  // --sim-backend cpu|gpu
  std::string log_level = "info";
  double status_interval = 1.0;  // s of wall time between status lines
  throng::app::NetOptions net;
  throng::app::VisionOptions vision;
  throng::app::HttpOptions http;
  throng::app::TuioOptions tuio;
  std::string mode;                  // --mode: replaces the scene's game mode
  std::string record;                // --record FILE
  std::string replay;                // --replay FILE
  std::string trajectories;          // --trajectories FILE.csv
  uint32_t trajectory_interval = 6;  // ticks between trajectory rows
};

// ---- Signals ------------------------------------------------------------------------------

// Written only by the signal handler, read by the loop. A handler may do nothing but set a
// flag of this type.
volatile std::sig_atomic_t g_stop_signal = 0;

void on_stop_signal(int signal_number) {
  g_stop_signal = signal_number;
}

void install_signal_handlers() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

bool stop_requested() {
  return g_stop_signal != 0;
}

// ---- Options and logging ------------------------------------------------------------------

// CLI11 2.1 reads unsigned options with strtoull(base 0), which takes "-3" for 2^64 - 3 and
// "010" for 8; a tick count must be what it looks like.
CLI::Validator decimal_count() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        const bool digits =
            !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        if (digits && (text == "0" || text.front() != '0')) return {};
        return "expected a non-negative decimal integer, got '" + text + "'";
      },
      "");
}

void add_options(CLI::App& app, Options& options) {
  // Ranges rather than CLI::NonNegativeNumber: its bound (DBL_MAX) makes unreadable errors.
  app.add_option("--scene", options.scene,
                 "Scene file (JSON); a relative path is looked up in the working directory, "
                 "then in the source tree")
      ->capture_default_str();
  app.add_option("--ticks", options.ticks, "Stop after this many ticks (0: no limit)")
      ->check(decimal_count())
      ->capture_default_str();
  app.add_option("--seconds", options.seconds,
                 "Stop after this many seconds of wall time (0: no limit)")
      ->check(CLI::Range(0.0, 1.0e9))
      ->capture_default_str();
  app.add_flag("--as-fast-as-possible", options.as_fast_as_possible,
               "Run ticks back-to-back instead of in real time");
  app.add_option("--threads", options.threads, "Simulation threads (0: hardware threads)")
      ->check(decimal_count())
      ->capture_default_str();
  app.add_option("--sim-backend", options.sim_backend,
                 "Where the crowd is stepped: cpu, or gpu (OpenGL 4.3 compute on a headless EGL "
                 "context; falls back to the CPU, with a warning, where there is none)")
      ->check(CLI::IsMember({"cpu", "gpu"}))
      ->capture_default_str();
  // transform, not check: only a transform may rewrite "DEBUG" to the "debug" spdlog expects.
  app.add_option("--log-level", options.log_level, "Log level")
      ->transform(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"},
                                CLI::ignore_case))
      ->capture_default_str();
  app.add_option("--status-interval", options.status_interval,
                 "Seconds of wall time between status lines")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  app.add_option("--mode", options.mode, "Game mode, replacing the scene's")
      ->check(CLI::IsMember({"installation", "herding", "evacuation"}));
  app.add_option("--record", options.record,
                 "Record the session (scene, every tick's inputs, state hashes) to this file");
  app.add_option("--replay", options.replay,
                 "Replay a recording tick for tick (no network, no camera) and check that the "
                 "world is the same after every tick")
      ->excludes("--record");
  app.add_option("--trajectories", options.trajectories,
                 "Write everyone's trajectory (real and virtual) to this CSV file");
  app.add_option("--trajectory-interval", options.trajectory_interval,
                 "Ticks between trajectory rows")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  throng::app::add_net_options(app, options.net);
  throng::app::add_vision_options(app, options.vision);
  throng::app::add_http_options(app, options.http);
  throng::app::add_tuio_options(app, options.tuio);
}

void configure_logging(const std::string& level_name) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("throng"));
  spdlog::set_level(spdlog::level::from_str(level_name));
}

// ---- Scene and world ----------------------------------------------------------------------

struct LoadedScene {
  SceneDesc desc;
  std::string path;
  std::string text;  // the file as read: recordings carry it
};

// Scripts and services run the server from anywhere, so the default scene (a path inside the
// repository) must resolve without a cd, installed or not (throng::paths); an explicit path
// that exists from the cwd always wins.
std::optional<LoadedScene> load_scene(const std::string& requested) {
  const std::vector<std::filesystem::path> roots = throng::paths::content_roots();
  const auto path = throng::paths::find_content(requested, roots);
  if (!path) {
    spdlog::error("scene file not found: {} (looked in {})", requested,
                  throng::paths::describe_search(roots));
    return std::nullopt;
  }
  auto scene = throng::scene::load_scene_file(path->string());
  if (!scene) {
    // The loader's message already names the file and the JSON path of the bad field.
    spdlog::error("cannot load scene: {}", scene.error().message);
    return std::nullopt;
  }
  std::ifstream in(*path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  spdlog::info("scene '{}' loaded from {}", scene->name, path->string());
  return LoadedScene{std::move(*scene), path->string(), text.str()};
}

// --mode replaces the scene's mode; the recording must say so too, or its replay would play
// the file's mode. The scene text was parsed once already, so it is valid JSON here.
bool apply_mode_option(LoadedScene& loaded, const std::string& mode) {
  if (mode.empty()) return true;
  SceneDesc& scene = loaded.desc;
  nlohmann::json doc = nlohmann::json::parse(loaded.text);
  doc["game"]["mode"] = mode;
  loaded.text = doc.dump(2);
  for (uint32_t m = 0; m < throng::sim::kGameModeCount; ++m) {
    const auto gm = static_cast<throng::sim::GameMode>(m);
    if (mode == throng::sim::mode_name(gm)) {
      if (gm == throng::sim::GameMode::Evacuation && scene.game.evacuation.exits.empty()) {
        spdlog::error("--mode evacuation: scene '{}' has no exits (game/evacuation/exits)",
                      scene.name);
        return false;
      }
      scene.game.mode = gm;
      return true;
    }
  }
  return false;
}

// ---- Tick schedule ------------------------------------------------------------------------

// Deadlines on the fixed grid start + slot * dt. Computing each one from the start (rather
// than adding dt to the previous one) keeps long runs free of accumulated rounding.
class TickSchedule {
public:
  TickSchedule(Clock::time_point start, double dt) : start_(start), dt_(dt) {}

  [[nodiscard]] Clock::time_point deadline() const { return at(slot_); }
  void advance() { ++slot_; }

  // Drops every deadline at or before `now`; returns how many ticks that skipped. The next
  // deadline stays on the grid, so simulated time lags wall time by exactly the ticks dropped.
  uint64_t drop_backlog(Clock::time_point now) {
    const double behind = std::chrono::duration<double>(now - deadline()).count();
    if (behind < 0.0) return 0;
    const auto skipped = static_cast<uint64_t>(std::floor(behind / dt_)) + 1;
    slot_ += skipped;
    return skipped;
  }

  [[nodiscard]] Clock::duration tolerance(double ticks) const { return seconds(ticks * dt_); }

private:
  static Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  [[nodiscard]] Clock::time_point at(uint64_t slot) const {
    return start_ + seconds(static_cast<double>(slot) * dt_);
  }

  Clock::time_point start_;
  double dt_;
  uint64_t slot_ = 0;
};

// ---- Status reporting ---------------------------------------------------------------------

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Snapshot times travel as Unix microseconds, so clients can compute their age.
uint64_t unix_us_now() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count());
}

// Counters for the whole run.
struct RunTotals {
  uint64_t ticks = 0;
  double tick_ms = 0.0;
  uint64_t late = 0;
  uint64_t dropped = 0;
};

// Collects tick times between status lines and prints one line per interval.
class StatusReporter {
public:
  StatusReporter(Clock::time_point start, double interval_s)
      : run_start_(start),
        interval_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(interval_s))) {
    reset(start, 0.0);
  }

  void record_tick(double tick_ms, const TickProfile& profile) {
    ++ticks_;
    tick_ms_sum_ += tick_ms;
    tick_ms_max_ = std::max(tick_ms_max_, tick_ms);
    phase_sum_ += profile;
  }

  // True when a line was printed (the caller refreshes its once-a-second figures then too).
  template <class VisionText>
  bool maybe_report(Clock::time_point now, const Director& director, const RunTotals& totals,
                    const throng::net::Server* server, VisionText&& vision_text) {
    if (now < next_report_) return false;
    std::string net = vision_text();
    if (server) {
      const throng::net::Counters c = server->counters();
      net += " | " + throng::app::net_status(c, net_before_, seconds_between(interval_start_, now));
      net_before_ = c;
    }
    report(now, director, totals, net);
    reset(now, director.world().time());
    return true;
  }

private:
  void reset(Clock::time_point now, double sim_time) {
    interval_start_ = now;
    interval_sim_start_ = sim_time;
    next_report_ = now + interval_;
    ticks_ = 0;
    tick_ms_sum_ = 0.0;
    tick_ms_max_ = 0.0;
    phase_sum_ = {};
  }

  void report(Clock::time_point now, const Director& director, const RunTotals& totals,
              const std::string& net) const {
    const World& world = director.world();
    const double n = ticks_ > 0 ? static_cast<double>(ticks_) : 1.0;
    const double wall = seconds_between(interval_start_, now);
    const double rtf = wall > 0.0 ? (world.time() - interval_sim_start_) / wall : 0.0;
    const Director::Census c = director.census();
    spdlog::info(
        "agents {} (virtual {}, tracked {}, ghosts {}, remote {}) | {}{} | tick {:.3f} ms mean, "
        "{:.3f} ms max [spawn {:.3f} grid {:.3f} groups {:.3f} forces {:.3f} integrate {:.3f} "
        "goals {:.3f}] | sim {:.2f} s, wall {:.2f} s, rtf {:.2f} | late {}, dropped {} | threads "
        "{}{}",
        world.size(), c.virtual_agents, c.tracked, c.ghosts, c.remote, director.mode_status(),
        director.paused() ? " (paused)" : "", tick_ms_sum_ / n, tick_ms_max_, phase_sum_.spawn / n,
        phase_sum_.grid / n, phase_sum_.groups / n, phase_sum_.forces / n, phase_sum_.integrate / n,
        phase_sum_.goals / n, world.time(), seconds_between(run_start_, now), rtf, totals.late,
        totals.dropped, world.thread_count(), net);
  }

  Clock::time_point run_start_;
  Clock::duration interval_;
  Clock::time_point interval_start_;
  Clock::time_point next_report_;
  double interval_sim_start_ = 0.0;
  uint64_t ticks_ = 0;
  double tick_ms_sum_ = 0.0;
  double tick_ms_max_ = 0.0;
  TickProfile phase_sum_;
  throng::net::Counters net_before_;
};

void log_summary(const Director& director, const RunTotals& totals, double wall_s) {
  const World& world = director.world();
  const double mean_ms =
      totals.ticks > 0 ? totals.tick_ms / static_cast<double>(totals.ticks) : 0.0;
  spdlog::info(
      "summary: ticks {}, simulated {:.3f} s, wall {:.3f} s, mean tick {:.3f} ms, agents {}, "
      "late {}, dropped {}",
      totals.ticks, world.time(), wall_s, mean_ms, world.size(), totals.late, totals.dropped);
  const auto& stats = world.stats();
  spdlog::info("world: spawned {}, despawned {}, arrived {}, rejected inputs {}, wall clamps {}",
               stats.spawned, stats.despawned, stats.arrived, stats.rejected_inputs,
               stats.wall_clamps);
  const Director::Census c = director.census();
  const auto f = director.fusion().stats();
  spdlog::info(
      "people: now {} tracked, {} ghosts; appeared {}, ghosted {}, returned {}, removed {}, "
      "handovers {}, rejected tracks {} | {}",
      c.tracked, c.ghosts, f.appeared, f.ghosted, f.returned, f.removed, f.handovers, f.rejected,
      director.mode_summary());
}

// ---- Main loop ----------------------------------------------------------------------------

bool limits_reached(const Options& options, const RunTotals& totals, Clock::time_point start) {
  if (options.ticks > 0 && totals.ticks >= options.ticks) return true;
  if (options.seconds > 0.0 && seconds_between(start, Clock::now()) >= options.seconds) return true;
  return false;
}

// What the loop drives besides the director; any of them may be absent.
struct Attachments {
  throng::app::Net* net = nullptr;
  throng::app::VisionLink* vision = nullptr;
  throng::app::RemoteTracks* remote = nullptr;
  throng::app::ServerMetrics* metrics = nullptr;
  throng::record::Recorder* recorder = nullptr;
  throng::game::TrajectoryWriter* trajectories = nullptr;
  throng::app::TuioLink* tuio = nullptr;
  throng::app::TuioInput* tuio_in = nullptr;
};

void deliver(throng::game::Outbox outbox, throng::net::Server& server) {
  for (const auto& e : outbox.events) server.publish_event(e);
  for (const auto& [session, result] : outbox.results) server.send_operator_result(session, result);
  for (const auto& [session, wire] : outbox.leaders) server.assign_leader(session, wire);
}

void update_metrics(throng::app::ServerMetrics& metrics, const Director& director,
                    const Attachments& a) {
  if (a.net) metrics.update_net(a.net->server->counters());
  if (a.vision) {
    for (const auto& cam : a.vision->cameras()) {
      metrics.update_camera(cam.name, throng::app::camera_figures(cam.stats));
    }
  }
  if (a.tuio) a.tuio->update_metrics();
  if (a.tuio_in) a.tuio_in->update_metrics();
  std::vector<std::string> reasons;
  if (director.paused()) reasons.emplace_back("paused by an operator");
  metrics.set_health_reasons(std::move(reasons));
}

RunTotals run_loop(Director& director, const Options& options, const Attachments& a) {
  SimBackend backend = director.world().backend();
  const Clock::time_point start = Clock::now();
  TickSchedule schedule{start, director.world().scene().sim.dt};
  StatusReporter reporter{start, options.status_interval};
  const Clock::duration late_tolerance = schedule.tolerance(kLateToleranceTicks);
  RunTotals totals;
  int burst = 0;  // ticks run back-to-back since the last sleep
  std::vector<throng::net::Command> commands;

  while (!stop_requested() && !limits_reached(options, totals, start)) {
    bool late = false;
    if (!options.as_fast_as_possible) {
      const Clock::time_point deadline = schedule.deadline();
      const Clock::time_point now = Clock::now();
      if (now < deadline) {
        // Loop again after waking: a signal or the --seconds limit may have come meanwhile.
        std::this_thread::sleep_until(deadline);
        burst = 0;
        continue;
      }
      if (burst >= kMaxCatchUpTicks) {
        const uint64_t dropped = schedule.drop_backlog(now);
        spdlog::debug("{:.1f} ms behind after {} catch-up ticks: dropping {} ticks",
                      ms_between(deadline, now), burst, dropped);
        totals.dropped += dropped;
        if (a.metrics) a.metrics->add_dropped_ticks(dropped);
        burst = 0;
        continue;
      }
      late = now - deadline > late_tolerance;
      if (late) ++totals.late;
    }

    const Clock::time_point tick_start = Clock::now();
    const double now_s = seconds_between(start, tick_start);
    commands.clear();
    if (a.net) throng::app::take_commands(*a.net->server, a.vision, a.remote, now_s, commands);
    throng::fusion::TickTracks tracks;
    if (a.vision) a.vision->collect(tracks);
    if (a.remote) a.remote->collect(tracks, now_s);
    if (a.tuio_in) a.tuio_in->collect(tracks);  // external trackers' TUIO cursors
    const uint64_t index = director.ticks();
    director.tick(commands, tracks);
    if (a.recorder) {
      if (auto st = a.recorder->write({index, {commands, tracks}, director.state_hash()});
          !st.ok()) {
        spdlog::error("{} (recording stops, the session goes on)", st.message);
      }
    }
    if (a.trajectories && index % options.trajectory_interval == 0) a.trajectories->write(director);
    throng::game::Outbox outbox = director.take_outbox();
    throng::protocol::ViewPtr view;  // one snapshot for the network and TUIO alike
    if (a.net && director.wire_tick() % a.net->ticks_per_snapshot == 0) view = director.snapshot();
    if (a.tuio) a.tuio->after_tick(director, outbox.events, view);
    if (a.net) {
      deliver(std::move(outbox), *a.net->server);
      if (view) {
        const uint32_t tick = view->tick;
        a.net->server->publish(throng::net::Frame{tick, unix_us_now(), std::move(view)});
      }
    }
    const Clock::time_point tick_end = Clock::now();
    const double tick_ms = ms_between(tick_start, tick_end);
    if (a.net) a.net->server->record_tick(tick_ms, late);
    if (a.metrics) {
      const Director::Census c = director.census();
      a.metrics->update_tick(tick_ms / 1000.0, late);
      a.metrics->update_world(c.virtual_agents, c.tracked, c.remote, c.ghosts,
                              director.world().time());
      a.metrics->update_sim_backend(director.world().backend() == SimBackend::Gpu);
    }
    if (director.world().backend() != backend) {  // a lost GPU, or an operator's reset
      backend = director.world().backend();
      if (backend == SimBackend::Gpu)
        spdlog::info("simulation on the GPU again: {}", director.world().backend_info());
      else
        spdlog::error("simulation moved to the CPU: {}", director.world().backend_info());
    }

    schedule.advance();
    ++burst;
    ++totals.ticks;
    totals.tick_ms += tick_ms;
    reporter.record_tick(tick_ms, director.world().profile());
    const auto vision_text = [&] {
      return throng::app::vision_status(a.vision, a.remote, director.fusion().people().size(),
                                        director.census().ghosts);
    };
    if (reporter.maybe_report(tick_end, director, totals, a.net ? a.net->server.get() : nullptr,
                              vision_text) &&
        a.metrics) {
      update_metrics(*a.metrics, director, a);
    }
  }

  if (stop_requested()) {
    spdlog::info("stopping on signal {}", static_cast<int>(g_stop_signal));
  }
  return totals;
}

// ---- Replay -------------------------------------------------------------------------------

// --trajectories: false (logged) when the file cannot be created.
bool open_trajectories(const Options& options,
                       std::unique_ptr<throng::game::TrajectoryWriter>& out) {
  if (options.trajectories.empty()) return true;
  auto t = throng::game::TrajectoryWriter::create(options.trajectories);
  if (!t) {
    spdlog::error("{}", t.error().message);
    return false;
  }
  out = std::move(*t);
  return true;
}

throng::game::DirectorOptions director_options(const Options& options) {
  throng::game::DirectorOptions d;
  d.threads = options.threads;
  d.sim_backend = throng::sim::parse_sim_backend(options.sim_backend).value_or(SimBackend::Cpu);
  return d;
}

// One line on where the crowd is stepped; a warning when the GPU was asked for and is not
// in use (no context, or a shader the driver refuses), so an operator sees why ticks are slow.
void log_sim_backend(const Options& options, const World& world) {
  if (world.backend() == SimBackend::Gpu && world.backend_info().ends_with(", software")) {
    // llvmpipe: right for CI, wrong for a venue whose card's driver EGL did not find.
    spdlog::warn("simulation on the GPU: {} (a software renderer: no GPU driver was found)",
                 world.backend_info());
  } else if (world.backend() == SimBackend::Gpu) {
    spdlog::info("simulation on the GPU: {}", world.backend_info());
  } else if (options.sim_backend == "gpu") {
    spdlog::warn("--sim-backend gpu is not in use: {} ({} CPU threads)", world.backend_info(),
                 world.thread_count());
  }
}

int run_replay(const Options& options) {
  auto player = throng::record::Player::open(options.replay);
  if (!player) {
    spdlog::error("{}", player.error().message);
    return kExitReplayError;
  }
  auto scene = throng::scene::parse_scene((*player)->scene_json(), (*player)->scene_source());
  if (!scene) {
    spdlog::error("recording {}: its scene does not load: {}", options.replay,
                  scene.error().message);
    return kExitSceneError;
  }
  auto director = Director::create(*scene, director_options(options));
  if (!director) {
    spdlog::error("cannot create the world: {}", director.error().message);
    return kExitWorldError;
  }
  log_sim_backend(options, (*director)->world());
  std::unique_ptr<throng::game::TrajectoryWriter> trajectories;
  if (!open_trajectories(options, trajectories)) return kExitReplayError;
  spdlog::info("replaying {} (scene '{}' from {}), {} threads", options.replay, scene->name,
               (*player)->scene_source(), (*director)->world().thread_count());
  const Clock::time_point start = Clock::now();
  uint64_t ticks = 0;
  while (auto record = (*player)->next()) {
    if (stop_requested() || (options.ticks > 0 && ticks >= options.ticks)) break;
    if (record->tick != ticks) {
      spdlog::error("recording {}: tick {} follows tick {}", options.replay, record->tick, ticks);
      return kExitReplayError;
    }
    (*director)->tick(record->inputs.commands, record->inputs.tracks);
    (void)(*director)->take_outbox();
    if (trajectories && ticks % options.trajectory_interval == 0) trajectories->write(**director);
    const uint64_t hash = (*director)->state_hash();
    if (hash != record->state_hash) {
      spdlog::error(
          "replay diverged at tick {}: recorded state hash {:016x}, replayed {:016x} (a "
          "recording replays tick-exact with the --sim-backend and device it was made with; "
          "this replay: sim {})",
          ticks, record->state_hash, hash, throng::sim::to_string((*director)->world().backend()));
      return kExitReplayError;
    }
    ++ticks;
  }
  if (!(*player)->error().empty()) {
    spdlog::error("{}", (*player)->error());
    return kExitReplayError;
  }
  const double wall_s = seconds_between(start, Clock::now());
  spdlog::info("replay: {} ticks reproduced, every state hash equal (final {:016x}), {:.3f} s",
               ticks, (*director)->state_hash(), wall_s);
  RunTotals totals;
  totals.ticks = ticks;
  log_summary(**director, totals, wall_s);
  return kExitOk;
}

// ---- A live session -----------------------------------------------------------------------

int run(const Options& options) {
  if (!options.replay.empty()) return run_replay(options);
  auto scene = load_scene(options.scene);
  if (!scene) return kExitSceneError;
  if (!apply_mode_option(*scene, options.mode)) return kExitSceneError;

  auto director = Director::create(scene->desc, director_options(options));
  if (!director) {
    spdlog::error("cannot create the world: {}", director.error().message);
    return kExitWorldError;
  }
  const World& world = (*director)->world();
  log_sim_backend(options, world);
  const double dt = world.scene().sim.dt;
  if (!(dt > 0.0) || !std::isfinite(dt)) {  // the schedule divides by dt
    spdlog::error("cannot run scene '{}': timestep {} s is not a positive number", scene->desc.name,
                  dt);
    return kExitWorldError;
  }

  std::unique_ptr<throng::app::Net> net;
  if (options.net.enabled) {
    auto started = throng::app::start_net(scene->desc, (*director)->scene_info(), options.net);
    if (!started) {
      spdlog::error("cannot start the network: {}", started.error().message);
      return kExitNetError;
    }
    net = std::move(*started);
    spdlog::info("listening on {}:{} (tcp+udp), {} snapshots/s, budget {} kbit/s per client{}{}{}",
                 options.net.bind, net->server->port(), options.net.snapshot_rate,
                 options.net.budget_kbps, options.net.encrypt ? ", encrypted" : "",
                 options.net.operator_secret.empty() ? "" : ", operators admitted",
                 options.net.vision_secret.empty() ? "" : ", remote vision admitted");
    // The mode the show starts in, as the event a change would send: the server hands the
    // newest one to every client that joins (SPEC.md §3.5), so HUDs know it from the start.
    throng::protocol::Event mode;
    mode.kind = throng::protocol::EventKind::ModeChange;
    const auto current = (*director)->modes().mode();
    mode.value = static_cast<int32_t>(current);
    mode.text = throng::sim::mode_name(current);
    net->server->publish_event(mode);
  }

  throng::app::TuioOptions tuio_options = options.tuio;
  if (auto st = throng::app::read_tuio_section(scene->text, tuio_options); !st.ok()) {
    spdlog::error("cannot load scene: {}", st.message);
    return kExitSceneError;
  }
  auto tuio = throng::app::TuioLink::start(scene->desc, tuio_options);
  if (!tuio) {
    spdlog::error("cannot start tuio: {}", tuio.error().message);
    return kExitNetError;
  }

  auto tuio_in = throng::app::TuioInput::start(scene->desc, tuio_options.input);
  if (!tuio_in) {
    spdlog::error("cannot start tuio input: {}", tuio_in.error().message);
    return kExitNetError;
  }

  auto vision = throng::app::VisionLink::start(scene->desc, options.vision);
  if (!vision) {
    spdlog::error("cannot start vision: {}", vision.error().message);
    return kExitVisionError;
  }
  throng::app::RemoteTracks remote;

  throng::app::ServerMetrics metrics;
  if (options.http.enabled()) {
    // The spectator page and its WebSocket beside /metrics and /health (issue 8).
    const auto spectator = [&net](throng::ops::HttpServer& http) {
      return throng::app::add_spectator_routes(http, net ? net->server.get() : nullptr);
    };
    if (auto st = metrics.start_http(options.http, spectator); !st.ok()) {
      spdlog::error("cannot start http: {}", st.message);
      return kExitNetError;
    }
  }

  std::unique_ptr<throng::record::Recorder> recorder;
  if (!options.record.empty()) {
    auto r = throng::record::Recorder::create(options.record, scene->path, scene->text);
    if (!r) {
      spdlog::error("{}", r.error().message);
      return kExitReplayError;
    }
    recorder = std::move(*r);
    spdlog::info("recording to {}", options.record);
  }
  std::unique_ptr<throng::game::TrajectoryWriter> trajectories;
  if (!open_trajectories(options, trajectories)) return kExitReplayError;

  spdlog::info("running: {} agents, dt {:.5f} s ({:.1f} Hz), sim {}, {} threads, mode {}, {}",
               world.size(), dt, 1.0 / dt, throng::sim::to_string(world.backend()),
               world.thread_count(), throng::sim::mode_name(scene->desc.game.mode),
               options.as_fast_as_possible ? "as fast as possible" : "real time");
  Attachments a;
  a.net = net.get();
  a.vision = vision->get();
  a.remote = &remote;
  a.metrics = &metrics;
  a.recorder = recorder.get();
  a.trajectories = trajectories.get();
  a.tuio = tuio->get();
  a.tuio_in = tuio_in->get();
  if (a.tuio) a.tuio->attach_metrics(metrics.registry());
  if (a.tuio_in) a.tuio_in->attach_metrics(metrics.registry());
  const Clock::time_point start = Clock::now();
  const RunTotals totals = run_loop(**director, options, a);
  const double wall_s = seconds_between(start, Clock::now());
  log_summary(**director, totals, wall_s);
  if (net) {
    spdlog::info("net: {}", throng::app::net_status(net->server->counters(), {}, wall_s));
  }
  if (*tuio) {
    (*tuio)->flush();
    spdlog::info("tuio: {}", (*tuio)->summary());
  }
  if (*tuio_in) spdlog::info("tuio-in: {}", (*tuio_in)->summary());
  if (recorder) {
    if (auto st = recorder->finish((*director)->state_hash()); !st.ok()) {
      spdlog::error("{}", st.message);
      return kExitReplayError;
    }
    const bool on_gpu = (*director)->world().backend() == SimBackend::Gpu;
    spdlog::info("recorded {} ticks ({} bytes) to {}; replay: throng-server --replay {}{}",
                 recorder->ticks(), recorder->bytes(), options.record, options.record,
                 on_gpu ? " --sim-backend gpu" : "");
    if (options.sim_backend == "gpu" && !on_gpu &&
        world.backend_info().find("failed at tick") != std::string::npos)
      spdlog::warn("the recording does not replay tick-exact on either backend: {}",
                   world.backend_info());
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // Before anything slow (loading, building fields): an early Ctrl-C must stop cleanly too.
  install_signal_handlers();

  CLI::App app{"Throng crowd-simulation server"};
  Options options;
  add_options(app, options);
  CLI11_PARSE(app, argc, argv);

  try {
    configure_logging(options.log_level);
    return run(options);
  } catch (const std::exception& e) {
    // Nothing should throw here; if something does, say what instead of calling terminate.
    spdlog::critical("unexpected error: {}", e.what());
    return kExitUnexpected;
  }
}
