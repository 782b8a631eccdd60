#pragma once
// The vision stage on its own thread: reads the camera, runs the pipeline, and publishes the
// newest track set. The simulation takes latest() each tick and never waits for vision (the
// seed paper's future work: vision and simulation fully asynchronous).
//
// A camera that is missing at start or disappears later is retried with backoff on the vision
// thread; meanwhile latest() keeps the last set (its timestamp says how old it is) and stats()
// says the camera is down. Only a source that can never work (a malformed URI, an unsupported
// format, a missing or bad camera file) is an error from start().

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "throng/vision/pipeline.hpp"

namespace throng::vision {

struct RunnerOptions {
  std::string source;  // a source URI (frame.hpp)
  // Without one, a synthetic source gives its true camera and any other source learns its
  // person-size model from the footage (config.size_model; size_model.hpp), starting from the
  // configured default camera.
  std::optional<std::filesystem::path> camera_file;
  VisionConfig config;
  double retry_min_s = 0.5;  // backoff between attempts to open a missing camera
  double retry_max_s = 5.0;
};

struct RunnerStats {
  uint64_t frames = 0;         // processed
  uint64_t bad_frames = 0;     // skipped (wrong size, undecodable)
  uint64_t source_errors = 0;  // disconnects, timeouts, failed opens
  bool connected = false;
  bool finished = false;  // a finite source ended
  double fps = 0;         // processed frames per second over the last second
  StageTimes times;       // of the last frame
  double capture_ms = 0;  // waiting for and decoding the last frame
  size_t confirmed_tracks = 0;
  std::string last_error;
  // The background model's CodebookModel::backend_info() ("gpu: <device>", "cpu, N threads",
  // or the CPU with the reason the GPU is not or no longer used); empty until the first frame
  // made the model.
  std::string codebook_backend;
  uint64_t relearns = 0;  // background trainings restarted by relearn_background()
  // Where the image <-> floor mapping comes from: "camera file", "synthetic", "default camera"
  // (no camera file, no size model fitted yet) or "size model" (learnt from the footage).
  std::string calibration_source;
};

class VisionRunner {
public:
  static Result<std::unique_ptr<VisionRunner>> start(RunnerOptions options);
  ~VisionRunner();
  VisionRunner(const VisionRunner&) = delete;
  VisionRunner& operator=(const VisionRunner&) = delete;

  // The newest track set (null before the first processed frame). Cheap; any thread.
  [[nodiscard]] std::shared_ptr<const TrackSet> latest() const;
  // Seconds since latest() was published (infinity before the first set).
  [[nodiscard]] double latest_age_s() const;
  // Both at once, consistent with each other.
  struct Published {
    std::shared_ptr<const TrackSet> tracks;
    double age_s = 0;
  };
  [[nodiscard]] Published latest_published() const;
  [[nodiscard]] RunnerStats stats() const;
  // The image <-> floor mapping the stage uses now: the camera file's, the synthetic camera's,
  // or (without a camera file) the default camera's until a size model is learnt, then the
  // size model's. Empty before the first frame of a camera without a camera file. Any thread.
  [[nodiscard]] Calibration calibration() const;
  // Starts a fresh background training at the next frame (the operator's relearn-background).
  // Any thread; requests made before that frame coalesce into one.
  void relearn_background();
  void stop();

private:
  VisionRunner(RunnerOptions options, Calibration calibration, std::unique_ptr<FrameSource> source);
  void run();
  void run_loop();
  bool ensure_source();
  Result<Pipeline> make_pipeline(cv::Size size);

  RunnerOptions options_;
  Calibration calibration_;
  std::unique_ptr<FrameSource> source_;
  std::optional<Pipeline> pipeline_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> relearn_{false};
  bool learn_size_ = false;
  mutable std::mutex mutex_;  // guards latest_, stats_ and current_calibration_
  Calibration current_calibration_;
  uint64_t calibration_changes_ = 0;  // of the pipeline's, when current_calibration_ was taken
  std::shared_ptr<const TrackSet> latest_;
  std::chrono::steady_clock::time_point published_;
  RunnerStats stats_;
  std::thread thread_;
};

// The calibration for a source: the camera file when given, the synthetic camera's own for a
// `synthetic:` source without one; otherwise an error saying a camera file is needed.
Result<Calibration> calibration_for(FrameSource& source,
                                    const std::optional<std::filesystem::path>& camera_file);
// Whether a source without a camera file must learn its size model (it is not synthetic).
[[nodiscard]] bool needs_size_model(FrameSource& source,
                                    const std::optional<std::filesystem::path>& camera_file);

}  // namespace throng::vision
