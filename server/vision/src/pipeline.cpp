#include "throng/vision/pipeline.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

namespace throng::vision {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Boxes of the tracks worth protecting (confirmed and lost ones for which `moved(id)`), grown
// by margin, clipped.
template <class Moved>
void draw_protect_mask(const TrackSet& tracks, float margin_px, Moved&& moved, cv::Mat& mask) {
  mask.setTo(0);
  const cv::Rect image(0, 0, mask.cols, mask.rows);
  for (const Track& t : tracks.tracks) {
    if (t.state == TrackState::Tentative || !moved(t.id)) continue;
    const cv::Rect2f grown(t.box.x - margin_px, t.box.y - margin_px, t.box.width + 2 * margin_px,
                           t.box.height + 2 * margin_px);
    const cv::Rect box = cv::Rect(grown) & image;
    if (box.area() > 0) mask(box).setTo(255);
  }
}

}  // namespace

void describe_appearance(const cv::Mat& bgr, const cv::Mat& mask, Detection& d, cv::Mat& hsv) {
  const cv::Rect box = cv::Rect(d.box) & cv::Rect(0, 0, bgr.cols, bgr.rows);
  d.appearance.fill(0);
  if (box.area() <= 0) return;
  cv::cvtColor(bgr(box), hsv, cv::COLOR_BGR2HSV);
  float total = 0;
  for (int y = 0; y < box.height; ++y) {
    const uint8_t* m = mask.ptr<uint8_t>(box.y + y) + box.x;
    const auto* px = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < box.width; ++x) {
      if (m[x] == 0) continue;
      const int h = px[x][0], sat = px[x][1], v = px[x][2];
      size_t bin;
      if (sat < 40) {
        bin =
            static_cast<size_t>(kHueBins * kSatBins + std::min(kGreyBins - 1, v * kGreyBins / 256));
      } else {
        const int sb = sat < 110 ? 0 : sat < 180 ? 1 : 2;
        bin = static_cast<size_t>(std::min(kHueBins - 1, h * kHueBins / 180) * kSatBins + sb);
      }
      d.appearance[bin] += 1;
      total += 1;
    }
  }
  if (total > 0)
    for (float& b : d.appearance) b /= total;
}

std::vector<Detection> find_people(const cv::Mat& bgr, const cv::Mat& clean_mask,
                                   const Calibration& calib, const BlobParams& blobs,
                                   HeadDetector* heads, cv::Mat& gray) {
  if (heads == nullptr) return find_blobs_in_clean_mask(clean_mask, calib, blobs);
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  return heads->detect(gray, clean_mask, calib);
}

Result<Pipeline> Pipeline::create(Calibration calibration, VisionConfig config, cv::Size size) {
  if (size.width <= 0 || size.height <= 0) {
    return Error{ErrorCode::BadInput,
                 fmt::format("frame size {}x{} is not positive", size.width, size.height)};
  }
  if (Status ok = CodebookModel::validate(config.codebook, size); !ok) return ok.error();
  if (Status ok = validate_blob_params(config.blobs); !ok) return ok.error();
  if (Status ok = validate_shadow_params(config.shadows); !ok) return ok.error();
  if (Status ok = Tracker::validate(config.tracker); !ok) return ok.error();
  const double cam = calibration.geometry().height_m;
  if (cam > 0 && !(cam > config.blobs.body_height_m)) {
    return Error{ErrorCode::BadInput,
                 fmt::format("the camera is {} m above the floor, not above a {} m person", cam,
                             config.blobs.body_height_m)};
  }
  if (config.threads < 1 || config.threads > 64) {
    return Error{ErrorCode::BadInput,
                 fmt::format("threads {} out of range [1, 64]", config.threads)};
  }
  const cv::Size calibrated = calibration.image_size();
  if (calibrated.width > 0 && calibrated != size) {
    return Error{ErrorCode::BadInput,
                 fmt::format("the camera file is for {}x{} images, the source gives {}x{}",
                             calibrated.width, calibrated.height, size.width, size.height)};
  }
  std::optional<HeadDetector> heads;
  if (config.detector == "slbp") {
    if (Status ok = validate_head_params(config.heads); !ok) return ok.error();
    const std::filesystem::path file =
        config.head_model.empty() ? default_head_model_path() : config.head_model;
    auto model = HeadModel::load(file);
    if (!model) return model.error();
    heads.emplace(std::move(*model), config.heads, config.blobs);
  }
  std::optional<HeadCnn> cnn;
  if (config.detector == "cnn") {
    auto net = HeadCnn::load(config.cnn_model.empty() ? default_head_cnn_path() : config.cnn_model,
                             config.cnn);
    if (!net) return net.error();
    cnn.emplace(std::move(*net));
  } else if (config.detector != "blobs" && config.detector != "slbp") {
    return Error{
        ErrorCode::BadInput,
        fmt::format("detector \"{}\" is not \"slbp\", \"cnn\" or \"blobs\"", config.detector)};
  }
  return Pipeline(std::move(calibration), std::move(config), size, std::move(heads),
                  std::move(cnn));
}

Pipeline::Pipeline(Calibration calibration, VisionConfig config, cv::Size size,
                   std::optional<HeadDetector> heads, std::optional<HeadCnn> cnn)
    : calibration_(std::move(calibration)),
      config_(std::move(config)),
      size_(size),
      background_(size, config_.codebook, config_.threads),
      tracker_(config_.tracker, calibration_),
      heads_(std::move(heads)),
      cnn_(std::move(cnn)),
      raw_foreground_(size, CV_8UC1, cv::Scalar(0)),
      foreground_(size, CV_8UC1, cv::Scalar(0)),
      protect_(size, CV_8UC1, cv::Scalar(0)),
      shadows_(config_.shadows) {}

void Pipeline::update_protect_mask() {
  if (!config_.protect_tracks) return;
  const TrackSet& set = tracker_.tracks();
  std::unordered_map<uint32_t, TrackOrigin> live;
  for (const Track& t : set.tracks) {
    auto it = origins_.find(t.id);
    TrackOrigin o = it != origins_.end() ? it->second : TrackOrigin{t.floor, false};
    const cv::Point2f d = t.floor - o.first;
    if (std::hypot(d.x, d.y) >= config_.protect_min_travel_m) o.moved = true;
    live.emplace(t.id, o);
  }
  origins_ = std::move(live);
  draw_protect_mask(
      set, config_.protect_margin_px,
      [this](uint32_t id) {
        auto it = origins_.find(id);
        return it != origins_.end() && it->second.moved;
      },
      protect_);
}

Status Pipeline::check_frame(const Frame& frame) const {
  if (frame.image.size() != size_ || frame.image.type() != CV_8UC3) {
    return Error{ErrorCode::BadFrame,
                 fmt::format("frame {} is {}x{} type {}, the pipeline takes {}x{} BGR", frame.index,
                             frame.image.cols, frame.image.rows, frame.image.type(), size_.width,
                             size_.height)};
  }
  return Ok{};
}

Status Pipeline::learn_background(const Frame& frame) {
  if (Status ok = check_frame(frame); !ok) return ok;
  return background_.apply(frame.image, raw_foreground_);
}

void Pipeline::reset_tracks() {
  tracker_ = Tracker(config_.tracker, calibration_, tracker_.next_id());
  origins_.clear();
  protect_.setTo(0);
}

void Pipeline::relearn_background() {
  background_ = CodebookModel(size_, config_.codebook, config_.threads);
  background_age_ = 1 << 30;
  raw_foreground_.setTo(0);
  foreground_.setTo(0);
  if (!shadow_mask_.empty()) shadow_mask_.setTo(0);
  detections_.clear();
  reset_tracks();
}

void Pipeline::set_calibration(Calibration calibration) {
  calibration_ = std::move(calibration);
  ++calibration_changes_;
  reset_tracks();
}

void Pipeline::learn_size_model(SizeFitParams params, bool in_background) {
  size_learning_.emplace();
  size_learning_->params = params;
  size_learning_->in_background = in_background;
}

Status Pipeline::size_model_status() const {
  if (!size_learning_ || size_fit_) return Ok{};
  if (!size_learning_->last) return size_learning_->last;
  return Error{
      ErrorCode::BadInput,
      fmt::format("{} isolated people seen, the size model needs at least {}",
                  size_learning_->observations.size(), size_learning_->params.min_observations)};
}

void Pipeline::update_size_model() {
  constexpr size_t kMaxObservations = 4000;  // the newest; older halves are forgotten
  constexpr int64_t kMaxInterval = 1600;
  SizeLearning& l = *size_learning_;
  if (background_.stats().training) return;
  collect_person_observations(foreground_, l.observations);
  if (l.observations.size() > kMaxObservations)
    l.observations.erase(l.observations.begin(),
                         l.observations.begin() + static_cast<ptrdiff_t>(kMaxObservations / 2));
  if (l.pending.valid()) {  // one fit at a time; frames go on meanwhile
    if (l.pending.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
    take_size_fit(l.pending.get());
    return;
  }
  if (--l.frames_until_fit > 0 ||
      static_cast<int>(l.observations.size()) < l.params.min_observations) {
    return;
  }
  l.frames_until_fit = l.interval;
  l.interval = std::min(kMaxInterval, 2 * l.interval);
  if (l.in_background) {
    // The thread owns copies: the pipeline may move, and its observations keep growing.
    l.pending = std::async(std::launch::async,
                           [observations = l.observations, size = size_, params = l.params] {
                             return fit_size_model(observations, size, params);
                           });
    return;
  }
  take_size_fit(fit_size_model(l.observations, size_, l.params));
}

void Pipeline::take_size_fit(Result<SizeFit> fit) {
  SizeLearning& l = *size_learning_;
  if (!fit) {
    if (l.last) spdlog::warn("vision: size model: {}", fit.error().message);
    l.last = fit.error();
    return;
  }
  l.last = Ok{};
  const bool moved = !size_fit_ ||
                     std::abs(fit->camera_height_m - size_fit_->camera_height_m) >
                         0.05 * size_fit_->camera_height_m ||
                     std::abs(fit->tilt_deg - size_fit_->tilt_deg) > 2.0 ||
                     cv::norm(fit->nadir_px - size_fit_->nadir_px) > 0.02 * size_.width;
  if (!moved) return;
  spdlog::info(
      "vision: size model from {} people: camera {:.2f} m high, tilt {:.1f} deg, focal {:.0f} "
      "px, nadir ({:.0f}, {:.0f}) px, {:.0f} % agree",
      fit->observations, fit->camera_height_m, fit->tilt_deg, fit->focal_px, fit->nadir_px.x,
      fit->nadir_px.y, 100 * fit->inlier_share);
  set_calibration(fit->calibration);
  size_fit_ = std::move(*fit);
}

Result<const TrackSet*> Pipeline::process(const Frame& frame) {
  if (Status ok = check_frame(frame); !ok) return ok.error();
  const Clock::time_point start = Clock::now();
  update_protect_mask();
  if (Status ok = background_.apply(frame.image, raw_foreground_,
                                    config_.protect_tracks ? protect_ : cv::Mat());
      !ok) {
    return ok.error();
  }
  if (config_.shadows.enabled && !background_.stats().training) {
    // The background changes slowly; its image is rebuilt every few frames, not every frame.
    constexpr int64_t kBackgroundRefresh = 10;
    if (++background_age_ >= kBackgroundRefresh) {
      background_image_ = background_.background_image();
      background_age_ = 0;
    }
    shadows_.apply(frame.image, background_image_, raw_foreground_, &shadow_mask_);
  }
  const Clock::time_point t_bg = Clock::now();
  clean_foreground(raw_foreground_, config_.blobs, foreground_);
  if (size_learning_) update_size_model();
  const Clock::time_point t_clean = Clock::now();
  if (cnn_) {
    // Without a camera file the calibration is a guess until the size model holds.
    const bool camera_known = !size_learning_ || size_fit_.has_value();
    detections_ = cnn_->detect(frame.image, foreground_, calibration_, camera_known);
  } else {
    detections_ = find_people(frame.image, foreground_, calibration_, config_.blobs,
                              heads_ ? &*heads_ : nullptr, gray_);
  }
  const Clock::time_point t_detect = Clock::now();
  if (config_.tracker.appearance_weight_m > 0)
    for (Detection& d : detections_) describe_appearance(frame.image, foreground_, d, hsv_);
  const Clock::time_point t_blobs = Clock::now();
  const TrackSet& set = tracker_.update(frame, detections_);
  times_.background = std::chrono::duration<double, std::milli>(t_bg - start).count();
  times_.blobs = std::chrono::duration<double, std::milli>(t_blobs - t_bg).count();
  times_.heads =
      heads_ || cnn_ ? std::chrono::duration<double, std::milli>(t_detect - t_clean).count() : 0;
  times_.tracking = ms_since(t_blobs);
  times_.total = ms_since(start);
  return &set;
}

}  // namespace throng::vision
