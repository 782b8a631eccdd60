#pragma once
// The server executable's vision side: one vision thread per local camera (the scene's
// cameras, or --camera), remote cameras (throng-vision processes sending TrackSets over the
// control channel), and each tick the newest track set of every camera with its age, for
// fusion (server/fusion) to map onto the world.
//
// Ages: a local camera's set is as old as the time since its runner published it. A remote
// set is as old as the time since it arrived plus the delay the sender reports (arrival minus
// capture, clamped to 0..kMaxRemoteDelayS): the two hosts' clocks need not agree, and a bad
// clock must not make live data look late or late data look live.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "throng/fusion/fusion.hpp"
#include "throng/protocol/control.hpp"
#include "throng/sim/scene.hpp"
#include "throng/sim/status.hpp"
#include "throng/vision/runner.hpp"

namespace throng::app {

struct VisionOptions {
  bool enabled = true;      // --no-vision turns it off
  std::string camera;       // --camera URI: replaces the scene's cameras ("none": no camera)
  std::string camera_file;  // --camera-file FILE (with --camera)
  std::string config;       // --vision-config FILE (with --camera; the scene names its own)
};

void add_vision_options(CLI::App& app, VisionOptions& options);

// The local cameras. Starting them is separate from collecting their tracks so that a world
// with no camera (or a replay) needs none of this.
class VisionLink {
public:
  // Null (no error) when there is no camera to run. Errors name the camera and the reason.
  static sim::Result<std::unique_ptr<VisionLink>> start(const sim::SceneDesc& scene,
                                                        const VisionOptions& options);

  // Appends the newest set of each camera that has published one.
  void collect(fusion::TickTracks& out);
  struct CameraStatus {
    std::string name;
    vision::RunnerStats stats;
  };
  [[nodiscard]] std::vector<CameraStatus> cameras() const;
  [[nodiscard]] size_t camera_count() const { return cameras_.size(); }

private:
  struct Camera {
    std::string name;
    std::unique_ptr<vision::VisionRunner> runner;
    std::shared_ptr<const vision::TrackSet> converted_from;  // the set `converted` came from
    fusion::TrackSet converted;
  };
  std::vector<Camera> cameras_;
};

// Remote cameras: the newest TrackSet of each (vision session, camera).
class RemoteTracks {
public:
  static constexpr double kMaxRemoteDelayS = 0.5;
  static constexpr double kForgetAfterS = 600.0;
  static constexpr size_t kMaxRemoteCameras = 64;

  void receive(uint32_t session, const protocol::TrackSet& set, uint64_t received_unix_us);
  // Appends each remote camera's newest set, aged to `now_unix_us`.
  void collect(fusion::TickTracks& out, uint64_t now_unix_us);
  [[nodiscard]] size_t camera_count() const { return sets_.size(); }
  [[nodiscard]] uint64_t received() const { return received_; }
  [[nodiscard]] uint64_t refused() const { return refused_; }  // over kMaxRemoteCameras

private:
  struct Entry {
    fusion::TrackSet set;
    uint64_t received_unix_us = 0;
    double delay_s = 0;
  };
  std::map<std::string, Entry> sets_;  // by fusion camera name "remote:<camera>"
  uint64_t received_ = 0;
  uint64_t refused_ = 0;
};

// " | vision 29.8 fps, 11 tracked, 4.10 ms/frame" per camera, for the status line.
std::string vision_status(const VisionLink* link, const RemoteTracks* remote, size_t people,
                          size_t ghosts);

}  // namespace throng::app
