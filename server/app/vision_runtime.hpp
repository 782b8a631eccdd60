#pragma once
// The server executable's vision side: one vision thread per local camera (the scene's
// cameras, or --camera), remote cameras (throng-vision processes sending TrackSets over the
// control channel), and each tick the newest track set of every camera with its age, for
// fusion (server/fusion) to map onto the world.
//
// Ages: a local camera's set is as old as the time since its runner published it. A remote
// set is as old as the time since it arrived (steady clock) plus how much later than usual it
// arrived: arrival minus capture is the network delay plus the two hosts' clock offset, which
// is unknown; its running minimum (allowed to creep up by kLagDriftPerS, for clocks that
// drift) stands for the offset, and only the excess over it, clamped to kMaxRemoteDelayS,
// counts. So a vision host whose clock is minutes off still delivers live data, and a set
// held up in the network still looks as old as it is.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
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
  std::string camera_name;  // --camera-name NAME (with --camera; empty: camera-0)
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
    std::string name;  // the scene's (CameraDesc::name), or --camera-name
    vision::RunnerStats stats;
  };
  [[nodiscard]] std::vector<CameraStatus> cameras() const;
  [[nodiscard]] size_t camera_count() const { return cameras_.size(); }
  // Starts a fresh background training of the camera of that name (empty: of every camera) at
  // its next frame; false when there is none of that name. Any thread.
  bool relearn_background(std::string_view name);

private:
  struct Camera {
    std::string name;
    std::unique_ptr<vision::VisionRunner> runner;
    std::shared_ptr<const vision::TrackSet> converted_from;  // the set `converted` came from
    fusion::TrackSet converted;
  };
  std::vector<Camera> cameras_;
};

// Remote cameras: the newest TrackSet of each (vision session, camera). A camera is named by
// its session too ("remote:SESSION:CAMERA"): two vision hosts that both call their camera
// v4l2:/dev/video0 are two cameras. A host that reconnects is a new camera to fusion, which
// re-associates its people by position (docs/fusion.md).
class RemoteTracks {
public:
  static constexpr double kMaxRemoteDelayS = 0.25;
  static constexpr double kLagDriftPerS = 1e-3;
  static constexpr double kForgetAfterS = 60.0;  // past fusion's ghost timeout
  static constexpr size_t kMaxRemoteCameras = 64;

  // `now_s`: the server's steady clock, in seconds (any origin, the same as collect's). True
  // for the first set of a camera fusion did not have (a new session, or one long silent).
  bool receive(uint32_t session, const protocol::TrackSet& set, uint64_t received_unix_us,
               double now_s);
  // Appends each remote camera's newest set, aged to `now_s`.
  void collect(fusion::TickTracks& out, double now_s);
  [[nodiscard]] size_t camera_count() const { return sets_.size(); }
  [[nodiscard]] uint64_t received() const { return received_; }
  [[nodiscard]] uint64_t refused() const { return refused_; }  // over kMaxRemoteCameras

private:
  struct Entry {
    fusion::TrackSet set;
    double arrived_s = 0;  // steady clock
    double delay_s = 0;    // how much later than the best seen it arrived
    double lag_min_s = 0;  // running minimum of arrival minus capture (Unix clocks)
    double lag_at_s = 0;   // when lag_min_s was last updated
    bool has_lag = false;
  };
  std::map<std::string, Entry> sets_;  // by fusion camera name
  uint64_t received_ = 0;
  uint64_t refused_ = 0;
};

// " | vision 29.8 fps, 11 tracked, 4.10 ms/frame" per camera, for the status line.
std::string vision_status(const VisionLink* link, const RemoteTracks* remote, size_t people,
                          size_t ghosts);

}  // namespace throng::app
