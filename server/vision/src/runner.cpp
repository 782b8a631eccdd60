#include "throng/vision/runner.hpp"

#include <chrono>
#include <limits>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "throng/vision/sources.hpp"
#include "throng/vision/synthetic.hpp"

namespace throng::vision {

namespace {

using Clock = std::chrono::steady_clock;

bool retryable(ErrorCode code) {
  return code == ErrorCode::NotFound || code == ErrorCode::Disconnected ||
         code == ErrorCode::Timeout || code == ErrorCode::Io;
}

}  // namespace

Result<Calibration> calibration_for(FrameSource& source,
                                    const std::optional<std::filesystem::path>& camera_file) {
  if (camera_file) return Calibration::load(*camera_file);
  if (auto* synthetic = dynamic_cast<SyntheticSource*>(unwrap_source(source))) {
    return synthetic->calibration();
  }
  return Error{ErrorCode::BadInput,
               fmt::format("source '{}' needs a camera file (image -> floor calibration; make "
                           "one with throng-calibrate)",
                           source.info().uri)};
}

bool needs_size_model(FrameSource& source,
                      const std::optional<std::filesystem::path>& camera_file) {
  return !camera_file && dynamic_cast<SyntheticSource*>(unwrap_source(source)) == nullptr;
}

Result<std::unique_ptr<VisionRunner>> VisionRunner::start(RunnerOptions options) {
  auto opened = open_source(options.source);
  std::unique_ptr<FrameSource> source;
  if (opened) {
    source = std::move(*opened);
  } else if (!retryable(opened.error().code)) {
    return opened.error();  // a malformed URI or unsupported format never works
  } else {
    spdlog::warn("vision: {} ({}); retrying in the background", opened.error().message,
                 error_code_name(opened.error().code));
  }
  if (Status ok = validate_size_model_params(options.config.size_model); !ok) {
    return ok.error();
  }

  // Without a camera file (and not synthetic) the size is learnt from the footage; until then
  // the configured default camera, made for the frame size once the first frame gives it.
  Calibration calibration;
  bool learn_size = false;
  if (options.camera_file) {
    auto calib = Calibration::load(*options.camera_file);
    if (!calib) return calib.error();
    calibration = std::move(*calib);
  } else if (source && !needs_size_model(*source, options.camera_file)) {
    auto calib = calibration_for(*source, options.camera_file);
    if (!calib) return calib.error();
    calibration = std::move(*calib);
  } else {
    learn_size = true;
    spdlog::info("vision: {} has no camera file: its person size is learnt from the footage",
                 options.source);
  }
  if (Status ok = CodebookModel::validate(options.config.codebook, cv::Size(64, 64)); !ok) {
    return ok.error();
  }
  // The head model is read when the first frame gives the pipeline its size; a missing or
  // broken one is refused here, at start-up, naming the file.
  if (options.config.detector == "slbp") {
    const auto file =
        options.config.head_model.empty() ? default_head_model_path() : options.config.head_model;
    if (auto model = HeadModel::load(file); !model) return model.error();
    // Which copy of the shipped model a service uses (installed or the source tree's).
    spdlog::info("vision: {} head model {}", options.source, file.string());
  }
  if (options.config.detector == "cnn") {
    const auto file =
        options.config.cnn_model.empty() ? default_head_cnn_path() : options.config.cnn_model;
    if (auto net = HeadCnn::load(file, options.config.cnn); !net) return net.error();
    spdlog::info("vision: {} head network {}", options.source, file.string());
  }
  std::unique_ptr<VisionRunner> runner(
      new VisionRunner(std::move(options), std::move(calibration), std::move(source)));
  runner->learn_size_ = learn_size;
  runner->stats_.calibration_source = learn_size                     ? "default camera"
                                      : runner->options_.camera_file ? "camera file"
                                                                     : "synthetic";
  runner->thread_ = std::thread([r = runner.get()] { r->run(); });
  return runner;
}

VisionRunner::VisionRunner(RunnerOptions options, Calibration calibration,
                           std::unique_ptr<FrameSource> source)
    : options_(std::move(options)),
      calibration_(std::move(calibration)),
      source_(std::move(source)),
      current_calibration_(calibration_) {}

VisionRunner::~VisionRunner() {
  stop();
}

Calibration VisionRunner::calibration() const {
  std::lock_guard lock(mutex_);
  return current_calibration_;
}

void VisionRunner::relearn_background() {
  relearn_.store(true);
}

void VisionRunner::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::shared_ptr<const TrackSet> VisionRunner::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

double VisionRunner::latest_age_s() const {
  std::lock_guard lock(mutex_);
  if (!latest_) return std::numeric_limits<double>::infinity();
  return std::chrono::duration<double>(Clock::now() - published_).count();
}

VisionRunner::Published VisionRunner::latest_published() const {
  std::lock_guard lock(mutex_);
  if (!latest_) return {nullptr, std::numeric_limits<double>::infinity()};
  return {latest_, std::chrono::duration<double>(Clock::now() - published_).count()};
}

RunnerStats VisionRunner::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

// Opens the source if it is not open, backing off between attempts; false while it is missing.
bool VisionRunner::ensure_source() {
  if (source_) return true;
  double wait_s = options_.retry_min_s;
  while (!stop_.load()) {
    auto opened = open_source(options_.source);
    if (opened) {
      source_ = std::move(*opened);
      spdlog::info("vision: {} open", options_.source);
      return true;
    }
    {
      std::lock_guard lock(mutex_);
      stats_.source_errors += 1;
      stats_.connected = false;
      stats_.last_error = opened.error().message;
    }
    const Clock::time_point until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>(wait_s));
    while (!stop_.load() && Clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    wait_s = std::min(wait_s * 2, options_.retry_max_s);
  }
  return false;
}

void VisionRunner::run() {
  try {
    run_loop();
  } catch (const std::exception& e) {
    // Nothing in the stage should throw (errors are values); if OpenCV or an allocation does,
    // vision stops and says why, and the simulation goes on without it.
    spdlog::error("vision: stopped by an unexpected error: {}", e.what());
    std::lock_guard lock(mutex_);
    stats_.last_error = e.what();
    stats_.finished = true;
    stats_.connected = false;
  }
}

// The pipeline for the first frame's size: without a camera file, on the default camera made
// for that size.
Result<Pipeline> VisionRunner::make_pipeline(cv::Size size) {
  if (learn_size_) {
    auto calib = default_camera(options_.config.size_model, size);
    if (!calib) return calib.error();
    calibration_ = std::move(*calib);
  }
  return Pipeline::create(calibration_, options_.config, size);
}

void VisionRunner::run_loop() {
  Clock::time_point window_start = Clock::now();
  uint64_t window_frames = 0;
  while (!stop_.load()) {
    if (!ensure_source()) break;
    const Clock::time_point t0 = Clock::now();
    Result<Frame> frame = source_->next();
    const double capture_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (!frame) {
      const Error& e = frame.error();
      std::lock_guard lock(mutex_);
      stats_.last_error = e.message;
      if (e.code == ErrorCode::EndOfStream) {
        stats_.finished = true;
        spdlog::info("vision: {} ended", source_->info().uri);
        break;
      }
      if (e.code == ErrorCode::BadFrame) {
        stats_.bad_frames += 1;
      } else {
        stats_.source_errors += 1;
        stats_.connected = false;
        // A reconnecting layer backs off and sleeps by itself; a source without one (e.g.
        // v4l2 with reconnect=0) would fail at once forever: drop it, ensure_source() backs off.
        if (retryable(e.code) && find_reconnecting(*source_) == nullptr) source_.reset();
      }
      continue;
    }
    if (!pipeline_) {
      Result<Pipeline> created = make_pipeline(frame->image.size());
      if (!created) {
        spdlog::error("vision: {}; vision stops, the simulation goes on", created.error().message);
        std::lock_guard lock(mutex_);
        stats_.last_error = created.error().message;
        stats_.finished = true;
        break;
      }
      pipeline_.emplace(std::move(*created));
      {
        std::lock_guard lock(mutex_);
        current_calibration_ = pipeline_->calibration();
      }
      // A live camera: the fit runs beside the frames, not inside one.
      if (learn_size_)
        pipeline_->learn_size_model(size_fit_params(options_.config.size_model), true);
      std::lock_guard lock(mutex_);
      stats_.codebook_backend = pipeline_->background().backend_info();
    }
    const bool relearn = relearn_.exchange(false);
    if (relearn) {
      pipeline_->relearn_background();
      spdlog::info("vision: {}: background training restarted", options_.source);
    }
    auto processed = pipeline_->process(*frame);
    std::lock_guard lock(mutex_);
    stats_.connected = true;
    stats_.relearns += relearn ? 1 : 0;
    if (pipeline_->calibration_changes() != calibration_changes_) {  // a size model landed
      calibration_changes_ = pipeline_->calibration_changes();
      current_calibration_ = pipeline_->calibration();
      stats_.calibration_source = "size model";
    }
    if (!processed) {
      stats_.bad_frames += 1;
      stats_.last_error = processed.error().message;
      continue;
    }
    latest_ = std::make_shared<const TrackSet>(**processed);
    published_ = Clock::now();
    stats_.frames += 1;
    stats_.times = pipeline_->times();
    if (stats_.codebook_backend != pipeline_->background().backend_info())  // a GPU failed
      stats_.codebook_backend = pipeline_->background().backend_info();
    stats_.capture_ms = capture_ms;
    stats_.confirmed_tracks = 0;
    for (const Track& t : latest_->tracks)
      if (t.state == TrackState::Confirmed) stats_.confirmed_tracks += 1;
    window_frames += 1;
    const double window_s = std::chrono::duration<double>(Clock::now() - window_start).count();
    if (window_s >= 1.0) {
      stats_.fps = static_cast<double>(window_frames) / window_s;
      window_frames = 0;
      window_start = Clock::now();
    }
  }
}

}  // namespace throng::vision
