#pragma once
// An .mp4 file from RGB frames through OpenCV's VideoWriter: H.264 (fourcc avc1, libx264 in
// Debian's OpenCV) when the backend has it, else MPEG-4 part 2 (mp4v), which every FFmpeg
// build has.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace throng::client_app {

class VideoRecorder {
public:
  // Throws AppError(Output) when neither codec opens the file.
  VideoRecorder(const std::string& path, int width, int height, double fps);
  ~VideoRecorder();
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  // rgb: width*height*3 bytes, top row first; written `copies` times (frame pacing).
  void write(const std::vector<uint8_t>& rgb, size_t copies = 1);
  void close();  // flushes the encoder; also done by the destructor
  [[nodiscard]] const std::string& codec() const { return codec_; }  // "avc1" or "mp4v"
  [[nodiscard]] size_t frames() const { return frames_; }

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string codec_;
  size_t frames_ = 0;
};

}  // namespace throng::client_app
