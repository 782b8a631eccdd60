// throng-vision: the vision stage as a process of its own, next to the camera (the seed's
// "vision on an embedded device, simulation on a remote computer"). It runs one camera through
// vision::VisionRunner and sends every new track set to a throng-server over the control
// channel as a vision-role client (protocol/SPEC.md §3.10), through net::TrackSender: the
// camera never waits for the network, and a server that goes away is reconnected. The sets
// name the camera by --camera-name (by default a name made from the URI), which stays the same
// across reconnects: an operator's relearn-background for that name, forwarded by the server,
// restarts the background training.
//
//   throng-vision --server HOST:PORT --camera URI [--camera-name NAME] [--camera-file F]
//                 [--vision-config F] [--name N] [--secret S | env THRONG_VISION_SECRET]
//                 [--seconds S] [--codebook-backend cpu|gpu] [--log-level L]
//
// Exit codes: 0 done (--seconds, SIGINT/SIGTERM, or a finite source ended), 2 a bad --server
// address, 4 the server refused the credentials or the protocol version, 5 a camera that can
// never work (malformed source URI, missing or broken camera file or vision config, a
// --camera-name that breaks the rule), 1 unexpected exception; bad command lines exit with
// CLI11's codes. Logs go to stderr.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/fmt/fmt.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "throng/net/track_sender.hpp"
#include "throng/paths/content_dir.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/operator_names.hpp"
#include "throng/scene/camera_name.hpp"
#include "throng/vision/runner.hpp"

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kExitOk = 0;
constexpr int kExitUnexpected = 1;
constexpr int kExitBadServer = 2;
constexpr int kExitRefused = 4;
constexpr int kExitVisionError = 5;

// How often the loop looks for a new track set: well under a frame at 30 fps, so a set waits
// at most a few ms before it is handed to the sender.
constexpr auto kPollPeriod = std::chrono::milliseconds(4);
// A capture time mapped from the source's clock that falls this far before the wall-clock
// estimate means the source clock jumped back or runs slow (a file looped, a camera
// restarted): map afresh. One after the estimate (beyond clock jitter) is impossible, since a
// frame is captured before it is processed: a source clock running fast (a synthetic or file
// source not paced to real time) is mapped afresh at once.
constexpr double kReanchorEarlyS = 0.25;
constexpr double kReanchorLateS = 0.002;

struct Options {
  std::string server;
  std::string camera;
  std::string camera_name;  // empty: made from the URI
  std::string camera_file;
  std::string vision_config;
  std::string name = "throng-vision";
  std::string secret;
  double seconds = 0;
  std::string codebook_backend;  // cpu | gpu; empty: the vision config's codebook.backend
  std::string log_level = "info";
};

volatile std::sig_atomic_t g_stop_signal = 0;

void on_stop_signal(int signal_number) {
  g_stop_signal = signal_number;
}

struct HostPort {
  std::string host;
  uint16_t port = 0;
};

// "host:port", "1.2.3.4:port" or "[::1]:port".
std::optional<HostPort> parse_host_port(const std::string& s) {
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return std::nullopt;
  std::string host = s.substr(0, colon);
  if (host.front() == '[') {
    if (host.size() < 3 || host.back() != ']') return std::nullopt;
    host = host.substr(1, host.size() - 2);
  }
  const std::string port_text = s.substr(colon + 1);
  if (port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  const unsigned long port = std::stoul(port_text);
  if (port == 0 || port > 65535) return std::nullopt;
  return HostPort{host, static_cast<uint16_t>(port)};
}

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Maps the source's capture timestamps (driver, media or synthetic clock: not the wall clock)
// to Unix time. The offset is fixed on the first set from when the runner published it minus
// its processing time, so the spacing between frames stays the source's own; it is fixed
// again when the mapping strays from that estimate (kReanchorEarlyS, kReanchorLateS).
class CaptureClock {
public:
  uint64_t unix_us(double timestamp_s, double published_age_s, double processing_ms) {
    const double estimate = unix_now_s() - published_age_s - processing_ms * 1e-3;
    const double mapped = timestamp_s + offset_s_;
    if (!anchored_ || mapped < estimate - kReanchorEarlyS || mapped > estimate + kReanchorLateS) {
      offset_s_ = estimate - timestamp_s;
      anchored_ = true;
    }
    const double t = timestamp_s + offset_s_;
    return t > 0 ? static_cast<uint64_t>(std::llround(t * 1e6)) : 0;
  }

private:
  bool anchored_ = false;
  double offset_s_ = 0;
};

throng::protocol::TrackState wire_state(throng::vision::TrackState s) {
  using throng::protocol::TrackState;
  switch (s) {
    case throng::vision::TrackState::Tentative:
      return TrackState::Tentative;
    case throng::vision::TrackState::Confirmed:
      return TrackState::Confirmed;
    case throng::vision::TrackState::Lost:
      return TrackState::Lost;
  }
  return TrackState::Tentative;
}

throng::protocol::TrackSet to_wire(const throng::vision::TrackSet& set, const std::string& camera,
                                   uint32_t sequence, uint64_t capture_unix_us) {
  throng::protocol::TrackSet out;
  out.camera = camera;
  out.sequence = sequence;
  out.capture_unix_us = capture_unix_us;
  out.tracks.reserve(std::min(set.tracks.size(), throng::protocol::kMaxTracks));
  for (const throng::vision::Track& t : set.tracks) {
    if (out.tracks.size() == throng::protocol::kMaxTracks) break;
    // The wire refuses non-finite numbers; a track without a finite position says nothing.
    if (!std::isfinite(t.floor.x) || !std::isfinite(t.floor.y)) continue;
    const auto finite_or_zero = [](float v) { return std::isfinite(v) ? v : 0.0f; };
    out.tracks.push_back({t.id, wire_state(t.state), t.floor.x, t.floor.y,
                          finite_or_zero(t.velocity.x), finite_or_zero(t.velocity.y)});
  }
  return out;
}

std::string sender_status(const throng::net::TrackSenderStatus& s, const std::string& server) {
  std::string text = s.connected
                         ? fmt::format("server {} connected (session {})", server, s.session_id)
                         : fmt::format("server {} not connected", server);
  text += fmt::format(", sent {}, coalesced {}, reconnects {}", s.sent, s.coalesced, s.reconnects);
  if (!s.connected && !s.last_error.empty()) text += " (" + s.last_error + ")";
  return text;
}

int run(const Options& options) {
  const auto where = parse_host_port(options.server);
  if (!where) {
    spdlog::critical("--server '{}': expected HOST:PORT (port 1..65535)", options.server);
    return kExitBadServer;
  }
  // Checked here, not by the command line parser: a service restarts on CLI11's codes, and a
  // bad name in its settings is cured by no restart. Empty (an unset setting): made from the URI.
  if (!options.camera_name.empty() && !throng::scene::is_camera_name(options.camera_name)) {
    spdlog::critical("--camera-name '{}': must be {}", options.camera_name,
                     throng::scene::kCameraNameRule);
    return kExitVisionError;
  }

  throng::vision::RunnerOptions ro;
  ro.source = options.camera;
  if (!options.camera_file.empty()) ro.camera_file = options.camera_file;
  if (!options.vision_config.empty()) {
    // "content/vision/default.json" resolves installed too (throng::paths).
    const auto found = throng::paths::find_content(options.vision_config);
    auto config = throng::vision::load_vision_config(
        found.value_or(std::filesystem::path{options.vision_config}));
    if (!config) {
      spdlog::critical("camera {}: {}", options.camera, config.error().message);
      return kExitVisionError;
    }
    ro.config = std::move(*config);
  }
  if (!options.codebook_backend.empty())  // checked by CLI11: cpu or gpu
    ro.config.codebook.backend = throng::vision::parse_codebook_backend(options.codebook_backend)
                                     .value_or(throng::vision::CodebookBackend::Cpu);
  const char* wanted_backend = throng::vision::to_string(ro.config.codebook.backend);
  auto runner = throng::vision::VisionRunner::start(std::move(ro));
  if (!runner) {
    spdlog::critical("camera {}: {}", options.camera, runner.error().message);
    return kExitVisionError;
  }

  const std::string camera_name = options.camera_name.empty()
                                      ? throng::scene::camera_name_from_uri(options.camera)
                                      : options.camera_name;
  throng::net::TrackSenderOptions so;
  so.host = where->host;
  so.port = where->port;
  so.name = options.name;
  so.secret = options.secret;
  so.on_command = [&camera_name, r = (*runner).get()](const throng::protocol::OperatorCommand& c) {
    if (c.op != throng::protocol::OperatorOp::RelearnBackground) {
      spdlog::warn("server sent operator command {}: not a vision process's, ignored",
                   throng::protocol::operator_op_name(c.op));
      return;
    }
    if (!c.text.empty() && c.text != camera_name) {
      spdlog::warn("server asked to relearn camera {}: this is camera {}, ignored", c.text,
                   camera_name);
      return;
    }
    spdlog::info("operator request {}: relearning the background of camera {}", c.request_id,
                 camera_name);
    r->relearn_background();
  };
  auto sender = throng::net::TrackSender::start(std::move(so));
  if (!sender) {
    spdlog::critical("{}", sender.error().message);
    return kExitBadServer;
  }
  spdlog::info("vision: camera {} ({}) running, sending to {}, codebook backend {} requested",
               camera_name, options.camera, options.server, wanted_backend);

  std::shared_ptr<const throng::vision::TrackSet> last;
  CaptureClock capture_clock;
  uint32_t sequence = 0;
  const auto start = Clock::now();
  auto next_status = start + std::chrono::seconds(1);
  bool backend_logged = false;
  int code = kExitOk;
  while (g_stop_signal == 0) {
    const auto now = Clock::now();
    if (options.seconds > 0 &&
        std::chrono::duration<double>(now - start).count() >= options.seconds)
      break;
    const throng::net::TrackSenderStatus st = (*sender)->status();
    if (st.fatal) {
      spdlog::critical("{}", st.last_error);
      code = kExitRefused;
      break;
    }
    const auto published = (*runner)->latest_published();
    if (published.tracks && published.tracks != last) {
      last = published.tracks;
      const throng::vision::RunnerStats rs = (*runner)->stats();
      const uint64_t at = capture_clock.unix_us(last->timestamp_s, published.age_s, rs.times.total);
      (*sender)->send(to_wire(*last, camera_name, ++sequence, at));
    }
    if (now >= next_status) {
      const throng::vision::RunnerStats rs = (*runner)->stats();
      // The model is made with the first frame: say once what it runs on (a GPU that could
      // not be used has been warned about, with the reason, by the model itself).
      if (!rs.codebook_backend.empty() && !backend_logged) {
        spdlog::info("vision: codebook background model on {}", rs.codebook_backend);
        backend_logged = true;
      }
      std::string camera = rs.connected
                               ? fmt::format("vision {:.1f} fps, {} confirmed, {:.2f} ms/frame",
                                             rs.fps, rs.confirmed_tracks, rs.times.total)
                               : fmt::format("vision: camera down ({})", rs.last_error);
      if (rs.relearns > 0) camera += fmt::format(", background relearnt {}x", rs.relearns);
      spdlog::info("{} | {}", camera, sender_status(st, options.server));
      next_status = now + std::chrono::seconds(1);
      if (rs.finished && published.tracks == last) {
        spdlog::info("camera {} ended", options.camera);
        break;
      }
    }
    std::this_thread::sleep_for(kPollPeriod);
  }
  if (g_stop_signal != 0) spdlog::info("stopping on signal {}", static_cast<int>(g_stop_signal));
  (*sender)->stop();
  (*runner)->stop();
  if (const std::string backend = (*runner)->stats().codebook_backend;
      !backend_logged && !backend.empty())  // a run shorter than the first status line
    spdlog::info("vision: codebook background model on {}", backend);
  const throng::net::TrackSenderStatus st = (*sender)->status();
  spdlog::info("vision: {} track sets made | {}", sequence, sender_status(st, options.server));
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);

  CLI::App app{"Throng remote vision: runs a camera and sends its tracks to a throng-server"};
  Options options;
  app.add_option("--server", options.server, "The server's control channel, HOST:PORT")->required();
  app.add_option("--camera", options.camera,
                 "Camera source URI (v4l2:, file:, images:, synthetic:)")
      ->required();
  app.add_option("--camera-name", options.camera_name,
                 "The camera's name on the server, for operators (relearn-background NAME); "
                 "empty or left out: made from the --camera URI");
  app.add_option("--camera-file", options.camera_file,
                 "Camera file (image -> floor calibration); needed unless the source is synthetic");
  app.add_option("--vision-config", options.vision_config, "Vision configuration JSON");
  app.add_option("--name", options.name, "Name shown to the server's operators")
      ->capture_default_str();
  app.add_option("--secret", options.secret, "The server's vision secret")
      ->envname("THRONG_VISION_SECRET");
  app.add_option("--seconds", options.seconds, "Stop after this many seconds (0: no limit)")
      ->check(CLI::Range(0.0, 1.0e9))
      ->capture_default_str();
  app.add_option("--codebook-backend", options.codebook_backend,
                 "Where the codebook background model runs: cpu, or gpu (OpenGL 4.3 compute; "
                 "falls back to the CPU where none); overrides the vision config's")
      ->check(CLI::IsMember({"cpu", "gpu"}));
  app.add_option("--log-level", options.log_level, "Log level")
      ->transform(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"},
                                CLI::ignore_case))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    spdlog::set_default_logger(spdlog::stderr_color_mt("throng-vision"));
    spdlog::set_level(spdlog::level::from_str(options.log_level));
    return run(options);
  } catch (const std::exception& e) {
    spdlog::critical("unexpected error: {}", e.what());
    return kExitUnexpected;
  }
}
