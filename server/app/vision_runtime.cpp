#include "vision_runtime.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "throng/paths/content_dir.hpp"
#include "throng/scene/camera_name.hpp"

namespace throng::app {

void add_vision_options(CLI::App& app, VisionOptions& options) {
  app.add_flag(
      "--no-vision", [&options](int64_t) { options.enabled = false; },
      "Do not run the scene's cameras");
  CLI::Option* camera = app.add_option(
      "--camera", options.camera,
      "Camera source URI (v4l2:, file:, images:, synthetic:), replacing the scene's; "
      "'none' runs without a camera");
  app.add_option("--camera-file", options.camera_file,
                 "Camera file (image -> floor calibration) for --camera");
  app.add_option("--vision-config", options.config, "Vision configuration JSON for --camera");
  // Only with --camera: the scene's cameras have names of their own (cameras[].name).
  app.add_option("--camera-name", options.camera_name,
                 "Name of --camera for operators (relearn-background), logs and metrics "
                 "(default: camera-0)")
      ->check(CLI::Validator(
          [](const std::string& name) {
            return scene::is_camera_name(name) ? std::string()
                                               : "must be " + std::string(scene::kCameraNameRule);
          },
          "NAME"))
      ->needs(camera);
}

sim::Result<std::unique_ptr<VisionLink>> VisionLink::start(const sim::SceneDesc& scene,
                                                           const VisionOptions& options) {
  if (!options.enabled || options.camera == "none") return std::unique_ptr<VisionLink>();
  std::vector<sim::CameraDesc> cameras = scene.cameras;
  if (!options.camera.empty()) {
    cameras = {
        sim::CameraDesc{options.camera, options.camera_file, options.config, options.camera_name}};
  }
  if (cameras.empty()) return std::unique_ptr<VisionLink>();

  // Before any camera starts: a SceneDesc built in code may leave names out or repeat one, and
  // operators, metrics and fusion tell the cameras apart by name.
  for (size_t k = 0; k < cameras.size(); ++k) {
    sim::CameraDesc& desc = cameras[k];
    if (desc.name.empty()) desc.name = scene::default_camera_name(k);
    if (!scene::is_camera_name(desc.name)) {
      return sim::Status::error(sim::ErrorCode::InvalidArgument,
                                "camera " + desc.source + ": its name \"" + desc.name +
                                    "\" must be " + std::string(scene::kCameraNameRule));
    }
    for (size_t other = 0; other < k; ++other) {
      if (cameras[other].name != desc.name) continue;
      return sim::Status::error(sim::ErrorCode::InvalidArgument,
                                "cameras " + std::to_string(other) + " and " + std::to_string(k) +
                                    " are both named " + desc.name);
    }
  }

  auto link = std::make_unique<VisionLink>();
  for (const sim::CameraDesc& desc : cameras) {
    vision::RunnerOptions ro;
    ro.source = desc.source;
    if (!desc.camera_file.empty()) ro.camera_file = desc.camera_file;
    if (!desc.vision_config.empty()) {
      // A shipped configuration named as in the repository resolves installed too.
      const auto found = paths::find_content(desc.vision_config);
      auto config =
          vision::load_vision_config(found.value_or(std::filesystem::path{desc.vision_config}));
      if (!config) {
        return sim::Status::error(sim::ErrorCode::InvalidArgument,
                                  "camera " + desc.source + ": " + config.error().message);
      }
      ro.config = std::move(*config);
    }
    auto runner = vision::VisionRunner::start(std::move(ro));
    if (!runner) {
      return sim::Status::error(sim::ErrorCode::InvalidArgument,
                                "camera " + desc.source + ": " + runner.error().message);
    }
    spdlog::info("vision: camera {} ({}) running", desc.name, desc.source);
    // Fusion's name for it too: unique (checked above), and a remote camera's carries a ':'
    // (RemoteTracks), which no camera name has.
    Camera cam;
    cam.name = desc.name;
    cam.runner = std::move(*runner);
    link->cameras_.push_back(std::move(cam));
  }
  return link;
}

namespace {

fusion::TrackState to_fusion(vision::TrackState s) {
  switch (s) {
    case vision::TrackState::Tentative:
      return fusion::TrackState::Tentative;
    case vision::TrackState::Confirmed:
      return fusion::TrackState::Confirmed;
    case vision::TrackState::Lost:
      return fusion::TrackState::Lost;
  }
  return fusion::TrackState::Tentative;
}

fusion::TrackState to_fusion(protocol::TrackState s) {
  return static_cast<fusion::TrackState>(static_cast<uint8_t>(s));  // same values (SPEC §3.10)
}

}  // namespace

void VisionLink::collect(fusion::TickTracks& out) {
  for (Camera& cam : cameras_) {
    const vision::VisionRunner::Published published = cam.runner->latest_published();
    if (!published.tracks) continue;
    if (published.tracks != cam.converted_from) {
      cam.converted_from = published.tracks;
      cam.converted.camera = cam.name;
      cam.converted.sequence = static_cast<uint32_t>(published.tracks->frame_index);
      cam.converted.tracks.clear();
      for (const vision::Track& t : published.tracks->tracks) {
        cam.converted.tracks.push_back(fusion::TrackObs{t.id, to_fusion(t.state), t.floor.x,
                                                        t.floor.y, t.velocity.x, t.velocity.y});
      }
    }
    cam.converted.age_s = published.age_s;
    out.cameras.push_back(cam.converted);
  }
}

std::vector<VisionLink::CameraStatus> VisionLink::cameras() const {
  std::vector<CameraStatus> out;
  for (const Camera& cam : cameras_) out.push_back({cam.name, cam.runner->stats()});
  return out;
}

bool VisionLink::relearn_background(std::string_view name) {
  bool found = false;
  for (Camera& cam : cameras_) {
    if (!name.empty() && cam.name != name) continue;
    cam.runner->relearn_background();
    found = true;
  }
  return found;
}

bool RemoteTracks::receive(uint32_t session, const protocol::TrackSet& set,
                           uint64_t received_unix_us, double now_s) {
  ++received_;
  const std::string name = fmt::format("remote:{}:{}", session, set.camera);
  const bool first = !sets_.contains(name);
  if (first && sets_.size() >= kMaxRemoteCameras) {
    ++refused_;
    return false;
  }
  Entry& e = sets_[name];
  e.set.camera = name;
  e.set.sequence = set.sequence;
  e.set.tracks.clear();
  for (const protocol::TrackInfo& t : set.tracks) {
    e.set.tracks.push_back(fusion::TrackObs{t.id, to_fusion(t.state), t.x, t.y, t.vx, t.vy});
  }
  e.arrived_s = now_s;
  const double lag =
      (static_cast<double>(received_unix_us) - static_cast<double>(set.capture_unix_us)) * 1e-6;
  if (!std::isfinite(lag)) {
    e.delay_s = 0;
    return first;
  }
  if (!e.has_lag) {
    e.lag_min_s = lag;
    e.has_lag = true;
  } else {
    // The minimum may creep up as the clocks drift apart; a real jump of the offset is
    // absorbed at the drift rate, clamped meanwhile.
    e.lag_min_s = std::min(lag, e.lag_min_s + kLagDriftPerS * std::max(0.0, now_s - e.lag_at_s));
  }
  e.lag_at_s = now_s;
  e.delay_s = std::clamp(lag - e.lag_min_s, 0.0, kMaxRemoteDelayS);
  return first;
}

void RemoteTracks::collect(fusion::TickTracks& out, double now_s) {
  for (auto it = sets_.begin(); it != sets_.end();) {
    const Entry& e = it->second;
    const double since = now_s - e.arrived_s;
    if (since > kForgetAfterS) {  // long gone: fusion has timed its people out already
      it = sets_.erase(it);
      continue;
    }
    ++it;
    fusion::TrackSet set = e.set;
    set.age_s = std::max(0.0, since) + e.delay_s;
    out.cameras.push_back(std::move(set));
  }
}

std::string vision_status(const VisionLink* link, const RemoteTracks* remote, size_t people,
                          size_t ghosts) {
  std::string out;
  if (link) {
    for (const VisionLink::CameraStatus& cam : link->cameras()) {
      const vision::RunnerStats& s = cam.stats;
      if (!s.connected && s.frames == 0) {
        out += fmt::format(" | vision {}: waiting ({})", cam.name, s.last_error);
        continue;
      }
      out += fmt::format(" | vision {:.1f} fps, {} confirmed, {:.2f} ms/frame{}{}", s.fps,
                         s.confirmed_tracks, s.times.total, s.connected ? "" : ", camera lost",
                         s.bad_frames > 0 ? fmt::format(", {} bad frames", s.bad_frames) : "");
    }
  }
  if (remote && remote->camera_count() > 0) {
    out += fmt::format(" | remote cameras {}, {} sets", remote->camera_count(), remote->received());
  }
  if (!out.empty() || people > 0) out += fmt::format(" | people {} ({} ghosts)", people, ghosts);
  return out;
}

}  // namespace throng::app
