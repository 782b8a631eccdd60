// Floor tracker: Lucas-Kanade on image points, constant-velocity Kalman on the floor, gated
// Hungarian association with detections. See tracker.hpp for the flow and the state machine.

#include "throng/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "throng/vision/hungarian.hpp"

namespace throng::vision {
namespace {

// 1 - Bhattacharyya coefficient of two normalised histograms, in [0, 1]; 0 when either is
// unknown (all zero), so a missing appearance never decides an assignment.
double appearance_distance(const Appearance& a, const Appearance& b) {
  double sa = 0, sb = 0, bc = 0;
  for (int i = 0; i < kAppearanceBins; ++i) {
    sa += a[static_cast<size_t>(i)];
    sb += b[static_cast<size_t>(i)];
    bc += std::sqrt(static_cast<double>(a[static_cast<size_t>(i)]) * b[static_cast<size_t>(i)]);
  }
  if (sa <= 0 || sb <= 0) return 0;
  return std::clamp(1.0 - bc / std::sqrt(sa * sb), 0.0, 1.0);
}

void blend_appearance(Appearance& track, const Appearance& detection, float rate) {
  float sum = 0;
  for (float v : detection) sum += v;
  if (sum <= 0) return;
  float have = 0;
  for (float v : track) have += v;
  if (have <= 0) {
    track = detection;
    return;
  }
  for (size_t i = 0; i < track.size(); ++i) track[i] += rate * (detection[i] - track[i]);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

double dist(cv::Point2f a, cv::Point2f b) {
  return std::hypot(static_cast<double>(a.x) - b.x, static_cast<double>(a.y) - b.y);
}

bool finite(cv::Point2f p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

bool inside(cv::Point2f p, cv::Size size, double margin) {
  return finite(p) && p.x >= -margin && p.y >= -margin && p.x < size.width - 1 + margin &&
         p.y < size.height - 1 + margin;
}

// Constant velocity over dt with white-noise acceleration of spectral density q
// (Bar-Shalom, Li & Kirubarajan 2001, §6.2.2: the discretised continuous white noise model).
void kalman_predict(cv::Vec4d& x, cv::Matx44d& P, double dt, double q) {
  if (dt <= 0) return;
  const cv::Matx44d F(1, 0, dt, 0,  //
                      0, 1, 0, dt,  //
                      0, 0, 1, 0,   //
                      0, 0, 0, 1);
  const double d2 = dt * dt / 2 * q, d3 = dt * dt * dt / 3 * q, d1 = dt * q;
  const cv::Matx44d Q(d3, 0, d2, 0,  //
                      0, d3, 0, d2,  //
                      d2, 0, d1, 0,  //
                      0, d2, 0, d1);
  x = F * x;
  P = F * P * F.t() + Q;
}

// Position measurement z with isotropic noise sigma.
void kalman_update(cv::Vec4d& x, cv::Matx44d& P, cv::Point2f z, double sigma) {
  const cv::Matx<double, 2, 4> H(1, 0, 0, 0, 0, 1, 0, 0);
  const cv::Matx22d S = H * P * H.t() + cv::Matx22d::eye() * (sigma * sigma);
  const cv::Matx<double, 4, 2> K = P * H.t() * S.inv();
  const cv::Vec2d y(z.x - x[0], z.y - x[1]);
  x += K * y;
  P = (cv::Matx44d::eye() - K * H) * P;
  P = (P + P.t()) * 0.5;
}

// Velocity measurement z with isotropic noise sigma.
void kalman_update_velocity(cv::Vec4d& x, cv::Matx44d& P, cv::Point2f z, double sigma) {
  const cv::Matx<double, 2, 4> H(0, 0, 1, 0, 0, 0, 0, 1);
  const cv::Matx22d S = H * P * H.t() + cv::Matx22d::eye() * (sigma * sigma);
  const cv::Matx<double, 4, 2> K = P * H.t() * S.inv();
  const cv::Vec2d y(z.x - x[2], z.y - x[3]);
  x += K * y;
  P = (cv::Matx44d::eye() - K * H) * P;
  P = (P + P.t()) * 0.5;
}

cv::Point2f position(const cv::Vec4d& x) {
  return {static_cast<float>(x[0]), static_cast<float>(x[1])};
}

}  // namespace

Tracker::Tracker(TrackerParams params, Calibration calibration, uint32_t first_id)
    : params_(params),
      calib_(std::move(calibration)),
      first_id_(std::max<uint32_t>(1, first_id)),
      next_id_(first_id_) {
  params_.lk_window_px = std::max(3, params_.lk_window_px | 1);
  params_.lk_pyramid_levels = std::max(0, params_.lk_pyramid_levels);
  params_.hits_to_confirm = std::max(1, params_.hits_to_confirm);
  params_.tentative_misses_to_delete = std::max(1, params_.tentative_misses_to_delete);
  params_.misses_to_lose = std::max(1, params_.misses_to_lose);
}

void Tracker::predict_all(double dt) {
  for (Internal& t : live_) {
    kalman_predict(t.x, t.P, dt, params_.accel_noise);
    t.predicted = position(t.x);
    t.lk_ok = false;
    t.lk_dt = 0;
    t.matched = false;
  }
}

void Tracker::run_lk(const cv::Mat& gray, double dt) {
  const cv::Size win(params_.lk_window_px, params_.lk_window_px);
  std::vector<cv::Mat> pyramid;
  const int levels = cv::buildOpticalFlowPyramid(gray, pyramid, win, params_.lk_pyramid_levels);
  const bool usable = params_.use_lk && !prev_pyramid_.empty() && prev_size_ == gray.size();
  std::vector<size_t> which;
  std::vector<cv::Point2f> p0;
  if (usable) {
    for (size_t i = 0; i < live_.size(); ++i) {
      const Internal& t = live_[i];
      // Only points placed by a detection or carried by LK since: a point put where the
      // prediction says lies on whatever is there (background, a neighbour).
      if (t.state == TrackState::Lost || !t.point_tracked ||
          !inside(t.image_point, gray.size(), 0)) {
        continue;
      }
      which.push_back(i);
      p0.push_back(t.image_point);
    }
  }
  if (!p0.empty()) {
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                params_.lk_iterations, params_.lk_epsilon);
    std::vector<cv::Point2f> p1, back;
    std::vector<uchar> st1, st2;
    std::vector<float> err1, err2;
    cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid, p0, p1, st1, err1, win, levels, crit, 0,
                             params_.lk_min_eigen);
    back = p0;  // initial guess for the backward pass: where the points came from
    cv::calcOpticalFlowPyrLK(pyramid, prev_pyramid_, p1, back, st2, err2, win, levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW, params_.lk_min_eigen);
    for (size_t k = 0; k < p0.size(); ++k) {
      Internal& t = live_[which[k]];
      if (!st1[k] || !st2[k] || !inside(p1[k], gray.size(), 0)) continue;
      if (dist(back[k], p0[k]) > params_.lk_fb_threshold_px) continue;
      if (params_.lk_max_error > 0 && err1[k] > params_.lk_max_error) continue;
      const cv::Point2f f =
          calib_.image_to_floor(p1[k], static_cast<float>(t.point_height_m)) + t.floor_offset;
      if (!finite(f) || dist(f, t.predicted) > params_.lk_gate_m) continue;
      // The flow must move like the person: LK on the background behind a person who is
      // hidden, or on a neighbour, moves differently from the prediction.
      const cv::Point2f f0 =
          calib_.image_to_floor(p0[k], static_cast<float>(t.point_height_m)) + t.floor_offset;
      if (!finite(f0)) continue;
      if (dt > 0) {
        const cv::Point2f v = (f - f0) * static_cast<float>(1.0 / dt);
        const double sv = std::sqrt(std::max(t.P(2, 2), t.P(3, 3)));
        const double gate = params_.lk_velocity_gate_m_per_s + 2 * sv;
        if (std::hypot(v.x - t.x[2], v.y - t.x[3]) > gate) continue;
        t.lk_velocity = v;
        t.lk_dt = dt;
      } else {
        t.lk_dt = 0;
      }
      t.lk_ok = true;
      t.lk_point = p1[k];
      t.lk_floor = f;
    }
  }
  prev_pyramid_ = std::move(pyramid);
  prev_size_ = gray.size();
}

void Tracker::update_lk_velocity(Internal& t) const {
  if (!(t.lk_dt > 0)) return;
  // LK's displacement is far more precise than the difference of two detections.
  const double ppm = std::max(1e-6, calib_.pixels_per_metre(t.lk_floor));
  const double sigma =
      std::max(params_.lk_velocity_min_sigma, params_.lk_flow_sigma_px / ppm / t.lk_dt);
  kalman_update_velocity(t.x, t.P, t.lk_velocity, sigma);
}

void Tracker::associate(const std::vector<Detection>& detections, std::vector<int>& det_track) {
  det_track.assign(detections.size(), -1);
  const double now = out_.timestamp_s;
  auto gate_of = [&](const Internal& t) {
    const double unseen = std::max(0.0, now - t.last_seen_s);
    return std::min(params_.max_gate_m, params_.gate_m + params_.gate_growth_m_per_s * unseen);
  };
  // Stage 1: live (tentative, confirmed) tracks; stage 2: lost tracks and what is left.
  for (int stage = 0; stage < 2; ++stage) {
    std::vector<size_t> rows, cols;
    for (size_t i = 0; i < live_.size(); ++i) {
      const bool lost = live_[i].state == TrackState::Lost;
      if (lost == (stage == 1)) rows.push_back(i);
    }
    for (size_t j = 0; j < detections.size(); ++j)
      if (det_track[j] < 0 && finite(detections[j].floor)) cols.push_back(j);
    if (rows.empty() || cols.empty()) continue;
    cv::Mat_<double> cost(static_cast<int>(rows.size()), static_cast<int>(cols.size()));
    double max_gate = 0;
    for (size_t r = 0; r < rows.size(); ++r) {
      const Internal& t = live_[rows[r]];
      // LK is a better guess than the prediction only from a point that a detection placed
      // last frame; a coasting track's point may sit on whoever now covers it.
      const cv::Point2f ref = t.lk_ok && t.misses == 0 ? t.lk_floor : t.predicted;
      const double gate = gate_of(t);
      max_gate = std::max(max_gate, gate);
      for (size_t c = 0; c < cols.size(); ++c) {
        const double d = dist(ref, detections[cols[c]].floor);
        const double look = params_.appearance_weight_m *
                            appearance_distance(t.appearance, detections[cols[c]].appearance);
        cost(static_cast<int>(r), static_cast<int>(c)) = d <= gate ? d + look : kInf;
      }
    }
    const std::vector<int> a = solve_assignment(cost, max_gate + params_.appearance_weight_m);
    for (size_t r = 0; r < rows.size(); ++r) {
      if (a[r] < 0) continue;
      det_track[cols[static_cast<size_t>(a[r])]] = static_cast<int>(rows[r]);
      live_[rows[r]].matched = true;
    }
  }
}

void Tracker::finish(const Frame& frame, const std::vector<Detection>& detections,
                     const std::vector<int>& det_track) {
  const double now = out_.timestamp_s;
  const cv::Size size = frame.image.empty() ? calib_.image_size() : frame.image.size();
  const CameraGeometry& geo = calib_.geometry();

  // Matched tracks: Kalman update with the detection.
  for (size_t j = 0; j < detections.size(); ++j) {
    if (det_track[j] < 0) continue;
    Internal& t = live_[static_cast<size_t>(det_track[j])];
    const Detection& d = detections[j];
    kalman_update(t.x, t.P, d.floor, params_.detection_sigma_m);
    if (params_.lk_velocity && t.lk_ok && t.misses == 0) update_lk_velocity(t);
    if (geo.height_m > 0) {
      // The detection's floor point is height-corrected: P = N + (Q - N)(H - h)/H, so
      // h = H (1 - (P - N).(Q - N) / |Q - N|^2) for the uncorrected floor point Q.
      const cv::Point2f q = calib_.image_to_floor(d.image_point, 0);
      const cv::Point2d qn(q.x - geo.nadir.x, q.y - geo.nadir.y);
      const cv::Point2d pn(d.floor.x - geo.nadir.x, d.floor.y - geo.nadir.y);
      if (qn.dot(qn) > 0.05 * 0.05) {
        const double h =
            std::clamp(geo.height_m * (1 - pn.dot(qn) / qn.dot(qn)), 0.0, 0.8 * geo.height_m);
        t.point_height_m = 0.7 * t.point_height_m + 0.3 * h;
      }
    } else {
      t.point_height_m = params_.point_height_m;
    }
    t.floor_offset =
        d.floor - calib_.image_to_floor(d.image_point, static_cast<float>(t.point_height_m));
    if (!finite(t.floor_offset)) t.floor_offset = {0, 0};
    t.image_point = d.image_point;
    t.point_tracked = true;
    t.box = d.box;
    blend_appearance(t.appearance, d.appearance, static_cast<float>(params_.appearance_rate));
    t.hits += 1;
    t.misses = 0;
    t.last_seen_s = now;
    t.confidence += static_cast<float>(params_.confidence_gain) * (d.score - t.confidence);
    if (t.state == TrackState::Lost ||
        (t.state == TrackState::Tentative && t.hits >= params_.hits_to_confirm)) {
      t.state = TrackState::Confirmed;
    }
  }

  // Unmatched tracks: coast on LK (a weaker measurement) or on the prediction.
  for (Internal& t : live_) {
    if (t.matched) continue;
    bool use_lk = t.lk_ok;
    if (use_lk) {
      for (const Internal& o : live_) {
        if (&o != &t && o.matched && dist(position(o.x), t.lk_floor) < params_.lk_capture_m) {
          use_lk = false;  // slid onto a person who was detected: not this one
          break;
        }
      }
    }
    const cv::Point2f old_point = t.image_point;
    if (use_lk) {
      kalman_update(t.x, t.P, t.lk_floor, params_.lk_sigma_m);
      if (params_.lk_velocity) update_lk_velocity(t);
      t.image_point = t.lk_point;
      t.confidence *= static_cast<float>(params_.coast_lk_decay);
    } else {
      const cv::Point2f p = calib_.floor_to_image(position(t.x) - t.floor_offset,
                                                  static_cast<float>(t.point_height_m));
      if (finite(p)) t.image_point = p;
      t.point_tracked = false;
      t.confidence *= static_cast<float>(params_.coast_decay);
    }
    t.box.x += t.image_point.x - old_point.x;
    t.box.y += t.image_point.y - old_point.y;
    t.misses += 1;
    const bool gone = !inside(t.image_point, size, params_.image_margin_px);
    switch (t.state) {
      case TrackState::Tentative:
        if (gone || t.misses >= params_.tentative_misses_to_delete) t.remove = true;
        break;
      case TrackState::Confirmed:
        if (gone || t.misses >= params_.misses_to_lose) t.state = TrackState::Lost;
        break;
      case TrackState::Lost:
        break;
    }
    if (t.state == TrackState::Lost && now - t.last_seen_s > params_.lost_timeout_s) {
      t.remove = true;
    }
  }
  std::erase_if(live_, [](const Internal& t) { return t.remove; });

  // Births: unmatched detections not on top of a live track.
  for (size_t j = 0; j < detections.size(); ++j) {
    const Detection& d = detections[j];
    if (det_track[j] >= 0 || !finite(d.floor) || !finite(d.image_point)) continue;
    if (d.score < params_.birth_min_score) continue;
    const bool crowded = std::any_of(live_.begin(), live_.end(), [&](const Internal& t) {
      return dist(position(t.x), d.floor) < params_.birth_separation_m;
    });
    if (crowded) continue;
    Internal t;
    t.id = next_id_++;
    t.state = params_.hits_to_confirm <= 1 ? TrackState::Confirmed : TrackState::Tentative;
    t.x = cv::Vec4d(d.floor.x, d.floor.y, 0, 0);
    const double sp = params_.detection_sigma_m * params_.detection_sigma_m;
    const double sv = params_.initial_speed_sigma * params_.initial_speed_sigma;
    t.P = cv::Matx44d::diag(cv::Vec4d(sp, sp, sv, sv));
    t.image_point = d.image_point;
    t.box = d.box;
    t.appearance = d.appearance;
    t.hits = 1;
    t.last_seen_s = now;
    t.confidence = static_cast<float>(params_.confidence_gain) * d.score;
    t.point_height_m = params_.point_height_m;
    if (geo.height_m > 0) {
      const cv::Point2f q = calib_.image_to_floor(d.image_point, 0);
      const cv::Point2d qn(q.x - geo.nadir.x, q.y - geo.nadir.y);
      const cv::Point2d pn(d.floor.x - geo.nadir.x, d.floor.y - geo.nadir.y);
      if (qn.dot(qn) > 0.05 * 0.05) {
        t.point_height_m =
            std::clamp(geo.height_m * (1 - pn.dot(qn) / qn.dot(qn)), 0.0, 0.8 * geo.height_m);
      }
    }
    t.floor_offset =
        d.floor - calib_.image_to_floor(d.image_point, static_cast<float>(t.point_height_m));
    if (!finite(t.floor_offset)) t.floor_offset = {0, 0};
    live_.push_back(t);
  }
}

const TrackSet& Tracker::update(const Frame& frame, const std::vector<Detection>& detections) {
  double dt = 0;
  if (have_time_ && std::isfinite(frame.timestamp_s)) {
    dt = std::clamp(frame.timestamp_s - last_time_, 0.0, params_.max_dt_s);
  }
  if (std::isfinite(frame.timestamp_s) && (!have_time_ || frame.timestamp_s > last_time_)) {
    last_time_ = frame.timestamp_s;
    have_time_ = true;
  }
  out_.frame_index = frame.index;
  out_.timestamp_s = have_time_ ? last_time_ : 0;

  predict_all(dt);
  if (!frame.image.empty() && (frame.image.type() == CV_8UC3 || frame.image.type() == CV_8UC1)) {
    cv::Mat gray;
    if (frame.image.channels() == 3) {
      cv::cvtColor(frame.image, gray, cv::COLOR_BGR2GRAY);
    } else {
      gray = frame.image;
    }
    run_lk(gray, dt);
  } else {
    prev_pyramid_.clear();
  }
  std::vector<int> det_track;
  associate(detections, det_track);
  finish(frame, detections, det_track);

  out_.tracks.clear();
  out_.tracks.reserve(live_.size());
  for (const Internal& t : live_) {
    Track o;
    o.id = t.id;
    o.state = t.state;
    o.floor = position(t.x);
    o.velocity = {static_cast<float>(t.x[2]), static_cast<float>(t.x[3])};
    o.confidence = std::clamp(t.confidence, 0.0f, 1.0f);
    o.box = t.box;
    o.image_point = t.image_point;
    o.head_point = calib_.geometry().height_m > params_.head_height_m
                       ? calib_.floor_to_image(o.floor, static_cast<float>(params_.head_height_m))
                       : t.image_point;
    o.frames_since_seen = t.misses;
    out_.tracks.push_back(o);
  }
  return out_;
}

Status Tracker::validate(const TrackerParams& p) {
  auto bad = [](const char* what) { return Status(Error{ErrorCode::BadInput, what}); };
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (p.lk_window_px < 3 || p.lk_window_px > 101 || p.lk_window_px % 2 == 0)
    return bad("lk_window_px must be odd, in [3, 101]");
  if (p.lk_pyramid_levels < 0 || p.lk_pyramid_levels > 8)
    return bad("lk_pyramid_levels must be in [0, 8]");
  if (p.lk_iterations < 1 || p.lk_iterations > 1000)
    return bad("lk_iterations must be in [1, 1000]");
  if (!in(p.lk_epsilon, 1e-6, 10)) return bad("lk_epsilon must be in [1e-6, 10]");
  if (!in(p.lk_fb_threshold_px, 0, 100)) return bad("lk_fb_threshold_px must be in [0, 100]");
  if (!in(p.lk_max_error, 0, 1e6)) return bad("lk_max_error must be in [0, 1e6]");
  if (!in(p.lk_min_eigen, 0, 1)) return bad("lk_min_eigen must be in [0, 1]");
  if (!in(p.lk_velocity_gate_m_per_s, 0, 100))
    return bad("lk_velocity_gate_m_per_s must be in [0, 100]");
  if (!in(p.lk_flow_sigma_px, 1e-3, 100)) return bad("lk_flow_sigma_px must be in [0.001, 100]");
  if (!in(p.lk_velocity_min_sigma, 1e-4, 100))
    return bad("lk_velocity_min_sigma must be in [1e-4, 100]");
  if (!in(p.gate_m, 0.01, 20)) return bad("gate_m must be in [0.01, 20]");
  if (!in(p.gate_growth_m_per_s, 0, 20)) return bad("gate_growth_m_per_s must be in [0, 20]");
  if (!in(p.max_gate_m, p.gate_m, 50)) return bad("max_gate_m must be in [gate_m, 50]");
  if (!in(p.lk_gate_m, 0, 20)) return bad("lk_gate_m must be in [0, 20]");
  if (!in(p.lk_capture_m, 0, 20)) return bad("lk_capture_m must be in [0, 20]");
  if (!in(p.birth_separation_m, 0, 20)) return bad("birth_separation_m must be in [0, 20]");
  if (!in(p.birth_min_score, 0, 1)) return bad("birth_min_score must be in [0, 1]");
  if (p.hits_to_confirm < 1 || p.hits_to_confirm > 1000)
    return bad("hits_to_confirm must be in [1, 1000]");
  if (p.tentative_misses_to_delete < 1 || p.tentative_misses_to_delete > 1000)
    return bad("tentative_misses_to_delete must be in [1, 1000]");
  if (p.misses_to_lose < 1 || p.misses_to_lose > 100000)
    return bad("misses_to_lose must be in [1, 100000]");
  if (!in(p.lost_timeout_s, 0, 3600)) return bad("lost_timeout_s must be in [0, 3600]");
  if (!in(p.image_margin_px, 0, 10000)) return bad("image_margin_px must be in [0, 10000]");
  if (!in(p.accel_noise, 1e-6, 1e4)) return bad("accel_noise must be in [1e-6, 1e4]");
  if (!in(p.detection_sigma_m, 1e-4, 10)) return bad("detection_sigma_m must be in [1e-4, 10]");
  if (!in(p.lk_sigma_m, 1e-4, 10)) return bad("lk_sigma_m must be in [1e-4, 10]");
  if (!in(p.initial_speed_sigma, 1e-3, 100))
    return bad("initial_speed_sigma must be in [0.001, 100]");
  if (!in(p.max_dt_s, 1e-3, 60)) return bad("max_dt_s must be in [0.001, 60]");
  if (!in(p.confidence_gain, 0, 1)) return bad("confidence_gain must be in [0, 1]");
  if (!in(p.coast_lk_decay, 0, 1)) return bad("coast_lk_decay must be in [0, 1]");
  if (!in(p.coast_decay, 0, 1)) return bad("coast_decay must be in [0, 1]");
  if (!in(p.point_height_m, 0, 3)) return bad("point_height_m must be in [0, 3]");
  if (!in(p.head_height_m, 0.5, 2.5)) return bad("head_height_m must be in [0.5, 2.5]");
  if (!in(p.appearance_weight_m, 0, 10)) return bad("appearance_weight_m must be in [0, 10]");
  if (!in(p.appearance_rate, 0, 1)) return bad("appearance_rate must be in [0, 1]");
  return Ok{};
}

}  // namespace throng::vision
