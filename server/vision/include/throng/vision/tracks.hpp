#pragma once
// What the vision stage produces: detections in one frame, and tracks across frames in floor
// coordinates (metres, the scene's frame), handed to the simulation.

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core/types.hpp>

namespace throng::vision {

// One person found in one frame. `image_point` is the point the tracker follows (the head for
// the head detector, the blob's top-of-person point for blobs); `floor` is where the person
// stands, already corrected for the person's height (calibration.hpp).
// Colour appearance of a detection: a hue x saturation histogram of its foreground pixels
// (hue in kHueBins, saturation in kSatBins, plus kGreyBins brightness bins for pixels too
// grey to have a hue), normalised to sum 1; all zero when not computed.
inline constexpr int kHueBins = 8, kSatBins = 3, kGreyBins = 4;
inline constexpr int kAppearanceBins = kHueBins * kSatBins + kGreyBins;
using Appearance = std::array<float, kAppearanceBins>;

struct Detection {
  cv::Rect2f box;           // image pixels
  cv::Point2f image_point;  // image pixels
  cv::Point2f floor;        // metres
  float score = 1;          // detector confidence in [0, 1]
  Appearance appearance{};  // optional (all zero: unknown)
};

enum class TrackState : uint8_t {
  Tentative,  // seen in too few frames to report as a person yet
  Confirmed,  // a person: reported to the simulation
  Lost,       // not matched recently; predicted forward, kept for re-acquisition
};

struct Track {
  uint32_t id = 0;  // stable for the track's life, never reused by the same tracker
  TrackState state = TrackState::Tentative;
  cv::Point2f floor;        // metres, at the frame's timestamp
  cv::Point2f velocity;     // metres per second
  float confidence = 0;     // in [0, 1]: falls while the track coasts unmatched
  cv::Rect2f box;           // image pixels
  cv::Point2f image_point;  // image pixels: the point the tracker follows
  // Image pixels: where the person's head is seen (the floor position at head height; the
  // followed point when the camera's height is unknown).
  cv::Point2f head_point;
  int frames_since_seen = 0;
};

struct TrackSet {
  int64_t frame_index = 0;
  double timestamp_s = 0;     // the frame's capture time
  std::vector<Track> tracks;  // every track; consumers pick Confirmed (and Lost, to coast)
};

}  // namespace throng::vision
