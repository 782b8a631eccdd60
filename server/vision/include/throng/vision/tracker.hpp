#pragma once
// People tracking on the floor (seed 000, §3.1.4, "Stage 5"): each track's image point is
// followed from frame to frame by pyramidal Lucas-Kanade (Bouguet; ALGORITHMS.md §5) with a
// forward-backward check, and fused with the frame's detections by a gated Hungarian
// assignment on floor distance. A constant-velocity Kalman filter per track, in floor
// coordinates, carries a person through short occlusions and missed detections.
//
// One update per frame:
//
//   frame ──gray──> pyramid ──LK fwd/bwd──> moved image points (good / bad)
//                                                │ image_to_floor
//   tracks ──Kalman predict(dt)──> predictions ──┴─> reference floor point per track
//   detections ─┐                                        │
//               └── Hungarian 1: tentative + confirmed ──┤ gated floor distance
//                   Hungarian 2: lost (re-acquisition) ──┘
//   matched: Kalman update (detection) · unmatched: LK as a weak measurement, or coast
//   unmatched detections: new tentative tracks (not on top of an existing one)
//
// States: Tentative -(hits_to_confirm detections)-> Confirmed -(misses_to_lose frames
// unmatched, or out of the image)-> Lost -(matched again)-> Confirmed; Lost for
// lost_timeout_s -> deleted. A tentative track missed tentative_misses_to_delete times in a row
// is deleted. Ids start at 1, are never reused; deleted tracks are not reported.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/calibration.hpp"
#include "throng/vision/error.hpp"
#include "throng/vision/frame.hpp"
#include "throng/vision/tracks.hpp"

namespace throng::vision {

struct TrackerParams {
  // --- Lucas-Kanade (cv::calcOpticalFlowPyrLK) ---
  int lk_window_px = 21;            // search window side, pixels (odd)
  int lk_pyramid_levels = 3;        // pyramid levels above the full image (maxLevel)
  int lk_iterations = 20;           // per level
  double lk_epsilon = 0.03;         // convergence, pixels
  double lk_fb_threshold_px = 1.0;  // forward-backward round-trip error above which flow is bad
  double lk_max_error = 40;         // LK's mean absolute patch difference (grey levels), above: bad
  double lk_min_eigen = 1e-4;       // minimum eigenvalue threshold (textureless patches fail)
  bool use_lk = true;               // false: prediction only (for comparison)

  // --- Association ---
  double gate_m = 0.6;               // detection within this floor distance of a track, metres
  double gate_growth_m_per_s = 0.8;  // the gate widens while a track goes unseen, m per s
  double max_gate_m = 1.5;           // ... up to this, metres
  double lk_gate_m = 0.35;           // LK point farther than this from the prediction: not used
  double lk_velocity_gate_m_per_s = 0.5;  // LK motion whose velocity differs from the
                                          // predicted one by more than this (plus 2 sigma of the
                                          // filter's velocity) is not the person's: not used, m/s
  double lk_capture_m = 0.25;             // LK point this close to another, matched track: not used
                                          // (it slid onto the person in front), metres
  double birth_separation_m = 0.35;  // no new track within this of an existing live one, metres
  // A detection scoring under this keeps a track alive but starts none: a detector can then
  // report its doubtful finds too, and a person it is sure of once is followed through the
  // frames where it is less sure (Zhang et al. 2022, ByteTrack, Sec. 3). 0: every detection
  // may start a track. [0, 1]
  double birth_min_score = 0;

  // Appearance (colour histograms of detections): in the assignment a pair costs its floor
  // distance plus appearance_weight_m * (1 - Bhattacharyya coefficient) between the track's
  // running histogram and the detection's; 0 turns it off. The gate stays on distance alone.
  // 0.6 measured (synthetic camera, 4 seeds): IDF1 0.767 -> 0.792 mean, MOTA unchanged (0.84);
  // 0.3 gave 0.791, 1.0 the same as 0.6.
  double appearance_weight_m = 0.6;
  double appearance_rate = 0.1;  // running histogram: h += rate * (detection - h)

  // --- Life cycle ---
  int hits_to_confirm = 3;             // detections matched before a track is Confirmed
  int tentative_misses_to_delete = 2;  // consecutive unmatched frames that delete a tentative
  int misses_to_lose = 12;             // consecutive unmatched frames before Confirmed -> Lost
  double lost_timeout_s = 2.0;         // seconds Lost (unseen) before the track is deleted
  double image_margin_px = 4;          // a point this far outside the image has left it

  // --- Kalman filter (state x, y, vx, vy in floor metres; white-noise acceleration) ---
  double accel_noise = 1.0;             // process noise spectral density q, m^2/s^3
  double detection_sigma_m = 0.08;      // detection measurement noise (std), metres
  double lk_sigma_m = 0.20;             // LK measurement noise when coasting (std), metres
  double lk_flow_sigma_px = 0.3;        // LK displacement noise (std), pixels: over the frame
                                        // interval, the noise of LK's velocity measurement
  double lk_velocity_min_sigma = 0.05;  // ... never taken as better than this, m/s
  bool lk_velocity = true;              // fuse LK's velocity into matched tracks too
  double initial_speed_sigma = 1.5;     // velocity std of a new track, m/s
  double max_dt_s = 0.5;                // a longer gap between frames is predicted as this long

  // --- Confidence in [0, 1] ---
  double confidence_gain = 0.35;  // matched: c += gain * (score - c)
  double coast_lk_decay = 0.95;   // per frame coasted on good LK: c *= this
  double coast_decay = 0.80;      // per frame coasted on prediction alone: c *= this

  // Height of the followed image point above the floor (metres) when it cannot be learned
  // (calibration without camera height). With a camera height, each track learns it from its
  // detections (the detection's floor is already height-corrected).
  double point_height_m = 0;
  // Height of the centre of a person's head above the floor, metres (0.5, 2.5]: with a camera
  // height, each track's head point is its floor position seen at this height.
  double head_height_m = 1.6;
};

class Tracker {
public:
  // Ids start at first_id (a tracker that replaces another keeps the ids unique).
  Tracker(TrackerParams params, Calibration calibration, uint32_t first_id = 1);

  // BadInput naming the first field out of its range (the constructor assumes valid params).
  [[nodiscard]] static Status validate(const TrackerParams& params);

  // Frames in time order; timestamps may be irregular (dt from frame.timestamp_s; a repeated or
  // backward timestamp predicts nothing). Detections' floor positions in metres. The returned
  // set is valid until the next update.
  const TrackSet& update(const Frame& frame, const std::vector<Detection>& detections);

  [[nodiscard]] const TrackSet& tracks() const { return out_; }
  [[nodiscard]] const TrackerParams& params() const { return params_; }
  [[nodiscard]] uint32_t tracks_started() const { return next_id_ - first_id_; }
  [[nodiscard]] uint32_t next_id() const { return next_id_; }

private:
  // One live track: Kalman state, the point Lucas-Kanade follows, counters.
  struct Internal {
    uint32_t id = 0;
    TrackState state = TrackState::Tentative;
    cv::Vec4d x;    // floor x, y (m), vx, vy (m/s)
    cv::Matx44d P;  // covariance of x
    cv::Point2f image_point;
    bool point_tracked = true;  // image_point placed by a detection or carried by LK since
    cv::Rect2f box;
    int hits = 0;            // detections matched, in all
    int misses = 0;          // consecutive frames unmatched
    double last_seen_s = 0;  // timestamp of the last matched detection
    float confidence = 0;
    double point_height_m = 0;  // learned height of image_point above the floor
    cv::Point2f floor_offset;   // detection floor - image_to_floor(image_point), last match
    Appearance appearance{};    // running colour histogram (all zero: none yet)
    // This frame's working values.
    cv::Point2f predicted;  // floor, after predict
    bool lk_ok = false;
    cv::Point2f lk_point;     // image
    cv::Point2f lk_floor;     // floor, offset applied
    cv::Point2f lk_velocity;  // LK floor displacement / lk_dt, m/s
    double lk_dt = 0;         // 0: no velocity from LK this frame
    bool matched = false;
    bool remove = false;
  };

  void predict_all(double dt);
  void run_lk(const cv::Mat& gray, double dt);
  void update_lk_velocity(Internal& t) const;
  void associate(const std::vector<Detection>& detections, std::vector<int>& det_track);
  void finish(const Frame& frame, const std::vector<Detection>& detections,
              const std::vector<int>& det_track);

  TrackerParams params_;
  Calibration calib_;
  std::vector<Internal> live_;
  uint32_t first_id_ = 1;
  uint32_t next_id_ = 1;
  bool have_time_ = false;
  double last_time_ = 0;
  std::vector<cv::Mat> prev_pyramid_;
  cv::Size prev_size_;
  TrackSet out_;
};

}  // namespace throng::vision
