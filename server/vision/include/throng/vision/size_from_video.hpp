#pragma once
// The size model of a camera from its footage alone (what `throng-calibrate --from-video`
// writes as a camera file): the background is learnt from the first frames, then every frame's
// cleaned foreground gives its isolated upright people (size_model.hpp), and one robust fit
// over all of them gives the camera.

#include <optional>
#include <string>

#include "throng/vision/pipeline.hpp"
#include "throng/vision/size_model.hpp"

namespace throng::vision {

struct VideoSizeFitOptions {
  std::string source;         // a source URI (frame.hpp)
  int64_t max_frames = 900;   // read at most this many (30 s at 30 fps)
  int training_frames = 100;  // background training (fewer when the clip is shorter)
  VisionConfig config;        // its size_model section sets the people's height and priors
};

struct VideoSizeFit {
  SizeFit fit;
  std::string uri;
  cv::Size image;
  int64_t frames = 0;  // read from the source
  // The source's true camera, where it has one (the synthetic camera), to judge the fit by.
  std::optional<Calibration> truth;
};

// BadInput with the reason when no fit can be made or it does not hold (a clip without enough
// isolated people, a rolled camera); the source's own errors as they come.
Result<VideoSizeFit> fit_size_model_from_video(const VideoSizeFitOptions& options);

}  // namespace throng::vision
