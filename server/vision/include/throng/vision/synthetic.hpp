#pragma once
// The synthetic camera: a top-down renderer of people walking on a textured floor, with its own
// ground truth. It is the built-in camera of the default demo and the backbone of the vision
// tests: every frame comes with each person's id, image box, floor position and head point, the
// true foreground mask (people, not shadows) and the true camera.
//
// The camera is a pinhole at `camera_height` metres above the floor point (cx, cy), looking
// straight down (or tilted by `tilt`), with the horizontal field of view `fov`. Each part of a
// person (legs, arms, torso, shoulders, head) is projected at its own height, so a person near the
// nadir is seen from above as head and shoulders and one far from it leans outwards, showing a
// side: the perspective lean grows with the distance from the nadir.
//
// Floor frame: metres, x to the right of the image, y up the image (right-handed, z up towards
// the camera). Image: pixels, 0-based, origin at the top-left pixel's centre.
//
// Options (URI `synthetic:key=value,key=value,...`; every key optional):
//   people=12          people in the scene at any time (the view plus a 1 m margin around it;
//                      those in the margin are walking in or out). 0..500
//   seed=1             everything random (floor, people, paths, noise) follows from it
//   width=640          image width, pixels, 16..8192
//   height=480         image height, pixels, 16..8192
//   fps=30             frame rate; frame timestamps are index / fps. (0, 1000]
//   frames=N           finite stream: next() returns EndOfStream after N frames. Default:
//                      infinite. 0..2^62
//   realtime=0         1: next() sleeps to deliver frames at fps (the demo); 0: as fast as asked
//   camera_height=4.5  metres above the floor, 2.5..50 (must clear the tallest person, 1.95 m)
//   fov=90             horizontal field of view, degrees (a wide lens), 10..150
//   cx=0, cy=0         floor point under the camera (the nadir), metres
//   noise=3            sensor noise sigma, grey levels, 0..50 (independent per pixel, channel
//                      and frame)
//   speed=1.3          mean walking speed, m/s (each person +-15 %; groups walk 10 % slower),
//                      0.2..3
//   groups=0.3         fraction of the people who walk in groups of 2-3, side by side, 0..1
//   standstill=0.2     fraction of the groups (a person alone is a group of one) that stop once
//                      in the view, stand still, then walk on, 0..1
//   stop_min=2         shortest stop, seconds, 0..600
//   stop_max=6         longest stop, seconds, stop_min..600
//   empty=0            seconds at the start with nobody in the view: people then walk in from
//                      the edges (for a background model's training). 0: people start spread
//                      over the scene, already walking. 0..3600
//   lights=off@5+on@8  scripted sudden illumination events, '+'-separated, each off@T or on@T
//                      (T in seconds from the start, ascending; an event that changes nothing
//                      is ignored). Default: none
//   off_gain=0.45      image gain while the lights are off, 0.05..1
//   off_gradient=0.15  spatial gradient while the lights are off (light left from one side):
//                      the gain varies by +-off_gradient/2 of itself across the image, 0..1
//   drift=0            slow illumination drift: gain * (1 + drift * sin(2 pi t / drift_period)),
//                      0..0.5
//   drift_period=60    seconds, 1..36000
//   shadow=0.33        how much darker a person's shadow is than the floor, 0..0.9 (0: no shadow)
//   light_azimuth=35   direction the light comes from, degrees anticlockwise from the floor's
//                      +x axis (shadows fall the other way); also shades the bodies
//   light_elevation=55 light elevation above the floor, degrees, 10..90 (90: no shadow offset;
//                      10: a low sun, shadows over five times a person's height)
//   shadow_softness=1  penumbra of the shadows: 1 an overcast-soft edge widening with height,
//                      0 a point light (the sun): hard edges, 0..2
//   tilt=0             the camera's tilt from looking straight down towards floor +y (up the
//                      image), degrees, 0..60: a mast or wall camera; people walk in the view's
//                      bounding rectangle, whose far side is cut 4 camera heights out
//   floor=random       the floor's look: random (one of four tiled or paved styles, by seed)
//                      or zebra (white bands on asphalt across floor y, nothing else)
// Unknown keys, missing '=', malformed or out-of-range values are Error{BadInput} naming the key.

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/error.hpp"
#include "throng/vision/frame.hpp"

namespace throng::vision {

struct LightEvent {
  double time_s = 0;  // from the start of the stream
  bool on = false;    // false: lights switched off (gain off_gain), true: back on
};

enum class SyntheticFloor : uint8_t { Random, Zebra };

struct SyntheticConfig {
  int people = 12;
  uint64_t seed = 1;
  int width = 640;
  int height = 480;
  double fps = 30;
  int64_t frames = -1;  // < 0: infinite
  bool realtime = false;
  double camera_height_m = 4.5;
  double fov_deg = 90;
  double cx = 0;
  double cy = 0;
  double noise = 3;
  double speed = 1.3;
  double groups = 0.3;
  double standstill = 0.2;
  double stop_min_s = 2;
  double stop_max_s = 6;
  double empty_s = 0;
  std::vector<LightEvent> lights;
  double off_gain = 0.45;
  double off_gradient = 0.15;
  double drift = 0;
  double drift_period_s = 60;
  double shadow = 0.33;
  double light_azimuth_deg = 35;
  double light_elevation_deg = 55;
  double shadow_softness = 1;
  double tilt_deg = 0;
  SyntheticFloor floor = SyntheticFloor::Random;
};

// Parses the options part of a `synthetic:` URI (without the scheme), e.g. "people=12,seed=1".
// An empty string gives the defaults. Errors: BadInput naming the key and the value.
Result<SyntheticConfig> parse_synthetic_options(std::string_view opts);
// The options string that parses back to `config` (every key; used as SourceInfo::uri).
std::string format_synthetic_options(const SyntheticConfig& config);
// The range checks of parse_synthetic_options, for a config built in code.
Status validate_synthetic_config(const SyntheticConfig& config);

struct GroundTruthPerson {
  uint32_t id = 0;         // >= 1, never reused within a stream
  cv::Rect2f box;          // image pixels: the whole projected body, clipped to the image
  cv::Point2f floor;       // where the person stands (between the feet), floor metres
  cv::Point2f head_image;  // the top of the head in the image (may lie outside it)
  bool visible = false;    // at least one pixel of the person in the image (after occlusion)
  float visibility = 0;    // fraction of the unclipped box inside the image, 0..1
  float height_m = 0;      // the person's height (the top of the head above the floor)
  // The centre of the head (the head ellipsoid's centre, half a head below the top) in the
  // image, pixels (may lie outside it). Drawn even where another person hides it.
  cv::Point2f head_centre;
  // The head's apparent size: the diameter of the circle with the area of the head's
  // silhouette in the image (the head ellipsoid as projected, no hair, hat brim or neck), pixels.
  float head_diameter_px = 0;
};

class SyntheticSource final : public FrameSource {
public:
  // A config that fails validate_synthetic_config is clamped into range (never a crash).
  explicit SyntheticSource(SyntheticConfig config);
  ~SyntheticSource() override;

  [[nodiscard]] const SourceInfo& info() const override;
  // The next frame (a new image each call). EndOfStream after `frames` frames.
  Result<Frame> next() override;

  // Of the last frame next() returned (empty before the first): everyone in the scene,
  // visible or not, ordered by id.
  [[nodiscard]] const std::vector<GroundTruthPerson>& ground_truth() const;
  // Of the last frame: CV_8UC1, 255 where a person is (after anti-aliasing, pixels at least half
  // covered), 0 elsewhere; shadows are not people. Overwritten by the next call of next().
  [[nodiscard]] const cv::Mat& true_mask() const;
  // The true camera: image->floor homography with CameraGeometry{camera_height, nadir}.
  [[nodiscard]] const Calibration& calibration() const;
  // Frames at which a sudden illumination event (lights off or on) takes effect: the first
  // frame whose timestamp is >= the event's time; within `frames` when the stream is finite.
  [[nodiscard]] std::vector<int64_t> illumination_event_frames() const;
  [[nodiscard]] const SyntheticConfig& config() const;

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

// One MOTChallenge ground-truth line `frame,id,x,y,w,h,conf,X,Y,Z` (frame 1-based, i.e.
// frame_index + 1; x, y, w, h the image box in pixels as above; conf 1 if visible else 0;
// X, Y the floor position in metres; Z = 0), ending with '\n'.
void write_mot_line(std::ostream& out, int64_t frame_index, const GroundTruthPerson& person);

}  // namespace throng::vision
