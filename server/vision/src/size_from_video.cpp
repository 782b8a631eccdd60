#include "throng/vision/size_from_video.hpp"

#include <algorithm>
#include <vector>

#include <fmt/format.h>

#include "throng/vision/sources.hpp"
#include "throng/vision/synthetic.hpp"

namespace throng::vision {

namespace {

// The next frame, skipping ones the source could not deliver; EndOfStream at the end.
Result<Frame> next_frame(FrameSource& source) {
  int consecutive_errors = 0;
  for (;;) {
    Result<Frame> frame = source.next();
    if (frame || frame.error().code == ErrorCode::EndOfStream) return frame;
    if (++consecutive_errors > 50) {
      return Error{frame.error().code,
                   fmt::format("source keeps failing: {}", frame.error().message)};
    }
  }
}

}  // namespace

Result<VideoSizeFit> fit_size_model_from_video(const VideoSizeFitOptions& options) {
  if (options.max_frames < 1 || options.training_frames < 1) {
    return Error{ErrorCode::BadInput, "frames to read and to train on must be at least 1"};
  }
  auto opened = open_source(options.source);
  if (!opened) return opened.error();
  FrameSource& source = **opened;
  VideoSizeFit out;
  out.uri = source.info().uri;
  out.image = {source.info().width, source.info().height};
  if (auto* synthetic = dynamic_cast<SyntheticSource*>(unwrap_source(source)))
    out.truth = synthetic->calibration();

  // The first frames are kept: they train the background, then are searched for people too
  // (on a short clip they are most of it).
  std::vector<Frame> head;
  const int64_t keep = std::min<int64_t>(options.training_frames, options.max_frames);
  bool ended = false;
  while (static_cast<int64_t>(head.size()) < keep) {
    Result<Frame> frame = next_frame(source);
    if (!frame) {
      if (frame.error().code != ErrorCode::EndOfStream) return frame.error();
      ended = true;
      break;
    }
    frame->image = frame->image.clone();  // a source may reuse its buffer
    head.push_back(std::move(*frame));
  }
  if (head.empty()) return Error{ErrorCode::BadInput, out.uri + ": the source gave no frame"};
  if (out.image.area() == 0) out.image = head.front().image.size();

  VisionConfig config = options.config;
  config.codebook.training_frames = static_cast<int>(head.size());
  config.codebook.training_max_gap = 0;
  auto calib = default_camera(config.size_model, out.image);
  if (!calib) return calib.error();
  auto pipeline = Pipeline::create(std::move(*calib), config, out.image);
  if (!pipeline) return pipeline.error();
  for (const Frame& f : head) {
    if (Status ok = pipeline->learn_background(f); !ok) return ok.error();
  }

  std::vector<PersonObservation> observations;
  const auto look = [&](const Frame& f) -> Status {
    auto processed = pipeline->process(f);
    if (!processed) return processed.error();
    collect_person_observations(pipeline->foreground(), observations);
    return Ok{};
  };
  for (const Frame& f : head) {
    if (Status ok = look(f); !ok) return ok.error();
  }
  out.frames = static_cast<int64_t>(head.size());
  head.clear();
  while (!ended && out.frames < options.max_frames) {
    Result<Frame> frame = next_frame(source);
    if (!frame) {
      if (frame.error().code != ErrorCode::EndOfStream) return frame.error();
      break;
    }
    if (Status ok = look(*frame); !ok) return ok.error();
    ++out.frames;
  }

  auto fit = fit_size_model(observations, out.image, size_fit_params(config.size_model));
  if (!fit) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{} ({} frames): {}", out.uri, out.frames, fit.error().message)};
  }
  out.fit = std::move(*fit);
  return out;
}

}  // namespace throng::vision
