#include "video_recorder.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "errors.hpp"

namespace throng::client_app {

struct VideoRecorder::Impl {
  cv::VideoWriter writer;
  cv::Mat bgr;
  int width = 0, height = 0;
};

VideoRecorder::VideoRecorder(const std::string& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  impl_->width = width;
  impl_->height = height;
  for (const char* codec : {"avc1", "mp4v"}) {
    const int fourcc = cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]);
    if (impl_->writer.open(path, cv::CAP_FFMPEG, fourcc, fps, cv::Size(width, height), true)) {
      codec_ = codec;
      return;
    }
  }
  throw AppError(ExitCode::Output, "--video " + path +
                                       ": OpenCV's VideoWriter opens neither H.264 (avc1) nor "
                                       "MPEG-4 (mp4v) for it (is the directory there?)");
}

VideoRecorder::~VideoRecorder() {
  close();
}

void VideoRecorder::write(const std::vector<uint8_t>& rgb, size_t copies) {
  if (!impl_->writer.isOpened() || copies == 0) return;
  if (rgb.size() != static_cast<size_t>(impl_->width) * impl_->height * 3) return;
  // VideoWriter wants BGR; the Mat wraps the caller's bytes without copying them.
  const cv::Mat frame(impl_->height, impl_->width, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::cvtColor(frame, impl_->bgr, cv::COLOR_RGB2BGR);
  for (size_t i = 0; i < copies; ++i) impl_->writer.write(impl_->bgr);
  frames_ += copies;
}

void VideoRecorder::close() {
  if (impl_ && impl_->writer.isOpened()) impl_->writer.release();
}

}  // namespace throng::client_app
