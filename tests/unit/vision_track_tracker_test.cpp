// Tracker on generated frames: textured discs moving over a noisy textured background, seen by
// a camera whose calibration is a plain scale (100 px per metre). Detections come from the
// discs' true positions (with a little noise) so that each test controls exactly what the
// detector sees.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <random>
#include <set>

#include <opencv2/imgproc.hpp>

#include "throng/vision/tracker.hpp"

namespace tv = throng::vision;

namespace {

constexpr double kPxPerM = 100;
constexpr int kW = 640, kH = 480;
constexpr double kRadiusPx = 20;

tv::Calibration scale_calibration() {
  auto c = tv::Calibration::from_homography(
      cv::Matx33d(1 / kPxPerM, 0, 0, 0, 1 / kPxPerM, 0, 0, 0, 1), {kW, kH});
  EXPECT_TRUE(c);
  return *c;
}

struct Disc {
  cv::Point2d start;     // floor, metres
  cv::Point2d velocity;  // m/s
  int seed = 0;          // texture
  cv::Point2d at(double t) const { return start + velocity * t; }
};

class Scene {
public:
  explicit Scene(uint32_t seed) : rng_(seed) {
    cv::theRNG().state = 0x9e3779b97f4a7c15ULL + seed;  // randu/randn: independent of test order
    background_.create(kH, kW, CV_8UC3);
    cv::randu(background_, cv::Scalar::all(70), cv::Scalar::all(110));
    std::uniform_int_distribution<int> x(0, kW), y(0, kH), r(3, 25), g(30, 200);
    for (int i = 0; i < 400; ++i) {
      cv::circle(background_, {x(rng_), y(rng_)}, r(rng_), cv::Scalar::all(g(rng_)), -1);
    }
    cv::GaussianBlur(background_, background_, {5, 5}, 1.5);
    for (auto& [pos, neg] : noise_) {
      cv::Mat n(kH, kW, CV_16SC3);
      cv::randn(n, 0, 3);
      n.convertTo(pos, CV_8UC3);
      cv::Mat m = -n;
      m.convertTo(neg, CV_8UC3);
    }
  }

  // Discs drawn in order (later on top); `hidden` ones are not drawn.
  cv::Mat render(const std::vector<Disc>& discs, double t, const std::set<size_t>& hidden = {}) {
    cv::Mat img = background_.clone();
    constexpr int kShift = 4;
    constexpr double kOne = 1 << kShift;
    for (size_t i = 0; i < discs.size(); ++i) {
      if (hidden.count(i)) continue;
      const cv::Point2d c = discs[i].at(t) * kPxPerM;
      auto pt = [&](cv::Point2d p) {
        return cv::Point(static_cast<int>(std::lround(p.x * kOne)),
                         static_cast<int>(std::lround(p.y * kOne)));
      };
      std::mt19937 tex(static_cast<uint32_t>(discs[i].seed));
      std::uniform_real_distribution<double> off(-kRadiusPx * 0.6, kRadiusPx * 0.6);
      std::uniform_int_distribution<int> grey(0, 255), rr(2, 6);
      cv::circle(img, pt(c), static_cast<int>(kRadiusPx * kOne), cv::Scalar(grey(tex), 60, 200), -1,
                 cv::LINE_AA, kShift);
      for (int k = 0; k < 14; ++k) {
        const cv::Point2d o(off(tex), off(tex));
        cv::circle(img, pt(c + o), rr(tex) * static_cast<int>(kOne),
                   cv::Scalar(grey(tex), grey(tex), grey(tex)), -1, cv::LINE_AA, kShift);
      }
    }
    // Sensor noise (std 3), from a small bank of precomputed frames: cheap per frame.
    const auto& [pos, neg] = noise_[frame_++ % noise_.size()];
    cv::add(img, pos, img);
    cv::subtract(img, neg, img);
    return img;
  }

  tv::Detection detect(const Disc& d, double t, double noise_m = 0.01) {
    std::normal_distribution<double> n(0, noise_m);
    const cv::Point2d f = d.at(t) + cv::Point2d(n(rng_), n(rng_));
    tv::Detection det;
    det.floor = cv::Point2f(f);
    det.image_point = cv::Point2f(d.at(t) * kPxPerM);
    det.box = cv::Rect2f(det.image_point.x - static_cast<float>(kRadiusPx),
                         det.image_point.y - static_cast<float>(kRadiusPx),
                         static_cast<float>(2 * kRadiusPx), static_cast<float>(2 * kRadiusPx));
    det.score = 0.9f;
    return det;
  }

  std::mt19937& rng() { return rng_; }

private:
  std::mt19937 rng_;
  cv::Mat background_;
  std::array<std::pair<cv::Mat, cv::Mat>, 5> noise_;  // (positive part, negative part)
  size_t frame_ = 0;
};

bool in_view(cv::Point2d floor) {
  const cv::Point2d p = floor * kPxPerM;
  return p.x >= 0 && p.y >= 0 && p.x < kW && p.y < kH;
}

// The confirmed track nearest to a floor point, within 0.3 m.
const tv::Track* nearest_confirmed(const tv::TrackSet& set, cv::Point2d floor) {
  const tv::Track* best = nullptr;
  double best_d = 0.3;
  for (const auto& t : set.tracks) {
    if (t.state != tv::TrackState::Confirmed) continue;
    const double d = std::hypot(t.floor.x - floor.x, t.floor.y - floor.y);
    if (d < best_d) best_d = d, best = &t;
  }
  return best;
}

// THRONG_TRACK_DEBUG=1: print every frame's tracks.
void dump(const tv::TrackSet& set, const std::vector<cv::Point2d>& truth) {
  if (!std::getenv("THRONG_TRACK_DEBUG")) return;
  std::printf("f%3lld t=%.3f", static_cast<long long>(set.frame_index), set.timestamp_s);
  for (const auto& p : truth) std::printf(" gt(%.2f,%.2f)", p.x, p.y);
  for (const auto& t : set.tracks) {
    std::printf(" | #%u %c (%.2f,%.2f) v(%.2f,%.2f) c%.2f m%d", t.id, "TCL"[int(t.state)],
                t.floor.x, t.floor.y, t.velocity.x, t.velocity.y, t.confidence,
                t.frames_since_seen);
  }
  std::printf("\n");
}

// Records, per object, the ids of the confirmed tracks that followed it.
struct IdLog {
  std::vector<std::set<uint32_t>> ids;
  std::vector<int> followed;  // frames with a confirmed track on the object
  explicit IdLog(size_t n) : ids(n), followed(n, 0) {}
  void add(size_t i, const tv::Track* t) {
    if (!t) return;
    ids[i].insert(t->id);
    followed[i] += 1;
  }
};

}  // namespace

TEST(VisionTracker, ConstantMotionGivesOneStableTrackPerObject) {
  Scene scene(1);
  const std::vector<Disc> discs{
      {{1.0, 1.0}, {1.0, 0.2}, 1}, {{5.0, 1.5}, {-0.6, 0.5}, 2}, {{3.0, 4.0}, {0.3, -0.8}, 3}};
  tv::Tracker tracker({}, scale_calibration());
  IdLog log(discs.size());
  const double dt = 1.0 / 30;
  for (int f = 0; f < 75; ++f) {
    const double t = f * dt;
    std::vector<tv::Detection> dets;
    for (const auto& d : discs) dets.push_back(scene.detect(d, t));
    const auto& set = tracker.update({scene.render(discs, t), f, t}, dets);
    {
      std::vector<cv::Point2d> gt;
      for (const auto& d : discs) gt.push_back(d.at(t));
      dump(set, gt);
    }
    for (size_t i = 0; i < discs.size(); ++i) log.add(i, nearest_confirmed(set, discs[i].at(t)));
    if (f == 74) {
      int confirmed = 0;
      for (const auto& tr : set.tracks) confirmed += tr.state == tv::TrackState::Confirmed;
      EXPECT_EQ(confirmed, 3);
      for (size_t i = 0; i < discs.size(); ++i) {
        const tv::Track* tr = nearest_confirmed(set, discs[i].at(t));
        ASSERT_NE(tr, nullptr);
        const cv::Point2d v = discs[i].velocity;
        const double err = std::hypot(tr->velocity.x - v.x, tr->velocity.y - v.y);
        EXPECT_LT(err, 0.1 * std::hypot(v.x, v.y))
            << "object " << i << " v " << tr->velocity << " want " << v;
        EXPECT_GT(tr->confidence, 0.8f);
        EXPECT_EQ(tr->frames_since_seen, 0);
        EXPECT_NEAR(tr->image_point.x, discs[i].at(t).x * kPxPerM, 1.0);
      }
    }
  }
  for (size_t i = 0; i < discs.size(); ++i) {
    EXPECT_EQ(log.ids[i].size(), 1u) << "object " << i << " changed id";
    EXPECT_GE(log.followed[i], 70);
  }
  EXPECT_EQ(tracker.tracks_started(), 3u);
}

TEST(VisionTracker, CrossingObjectsKeepTheirIds) {
  for (double y_offset : {0.0, 0.25}) {
    Scene scene(2);
    // A goes right, B goes left on top of it; A's detection is missing while B covers it.
    const std::vector<Disc> discs{{{1.0, 2.4}, {1.2, 0.0}, 11},
                                  {{5.4, 2.4 + y_offset}, {-1.2, 0.0}, 12}};
    tv::Tracker tracker({}, scale_calibration());
    IdLog log(discs.size());
    const double dt = 1.0 / 30;
    int occluded = 0;
    for (int f = 0; f < 110; ++f) {
      const double t = f * dt;
      std::vector<tv::Detection> dets;
      const double sep = cv::norm(discs[0].at(t) - discs[1].at(t)) * kPxPerM;
      if (sep > 1.5 * kRadiusPx) {
        dets.push_back(scene.detect(discs[0], t));
      } else {
        ++occluded;
      }
      dets.push_back(scene.detect(discs[1], t));
      const auto& set = tracker.update({scene.render(discs, t), f, t}, dets);
      {
        std::vector<cv::Point2d> gt;
        for (const auto& d : discs) gt.push_back(d.at(t));
        dump(set, gt);
      }
      if (sep > 2.5 * kRadiusPx) {  // attribute only when unambiguous
        for (size_t i = 0; i < discs.size(); ++i)
          log.add(i, nearest_confirmed(set, discs[i].at(t)));
      }
    }
    if (y_offset == 0.0) {
      EXPECT_GT(occluded, 5);
    }
    for (size_t i = 0; i < discs.size(); ++i) {
      EXPECT_EQ(log.ids[i].size(), 1u) << "offset " << y_offset << " object " << i;
      EXPECT_GE(log.followed[i], 80) << "offset " << y_offset << " object " << i;
    }
    ASSERT_FALSE(log.ids[0].empty());
    ASSERT_FALSE(log.ids[1].empty());
    EXPECT_NE(*log.ids[0].begin(), *log.ids[1].begin());
  }
}

TEST(VisionTracker, DetectionGapKeepsTheId) {
  // Visible but undetected (LK carries it), and hidden and undetected (the Kalman filter does).
  for (bool hidden : {false, true}) {
    Scene scene(3);
    const std::vector<Disc> discs{{{1.0, 1.0}, {0.9, 0.6}, 21}};
    tv::Tracker tracker({}, scale_calibration());
    IdLog log(1);
    const double dt = 1.0 / 30;
    for (int f = 0; f < 70; ++f) {
      const double t = f * dt;
      const bool gap = f >= 30 && f < 40;  // 10 frames
      std::vector<tv::Detection> dets;
      if (!gap) dets.push_back(scene.detect(discs[0], t));
      std::set<size_t> hide;
      if (gap && hidden) hide.insert(0);
      const auto& set = tracker.update({scene.render(discs, t, hide), f, t}, dets);
      {
        std::vector<cv::Point2d> gt;
        for (const auto& d : discs) gt.push_back(d.at(t));
        dump(set, gt);
      }
      log.add(0, nearest_confirmed(set, discs[0].at(t)));
      if (gap) {
        ASSERT_EQ(set.tracks.size(), 1u);
        EXPECT_EQ(set.tracks[0].frames_since_seen, f - 29);
        if (f == 39) {
          EXPECT_LT(set.tracks[0].confidence, 0.85f);
          const double err = cv::norm(cv::Point2d(set.tracks[0].floor) - discs[0].at(t));
          EXPECT_LT(err, 0.1) << (hidden ? "hidden" : "visible");
        }
      }
    }
    EXPECT_EQ(log.ids[0].size(), 1u) << (hidden ? "hidden" : "visible");
    EXPECT_GE(log.followed[0], 65) << (hidden ? "hidden" : "visible");
    EXPECT_EQ(tracker.tracks_started(), 1u);
  }
}

TEST(VisionTracker, SpuriousDetectionIsNeverConfirmed) {
  Scene scene(4);
  const std::vector<Disc> discs{{{1.0, 1.0}, {0.8, 0.3}, 31}};
  tv::Tracker tracker({}, scale_calibration());
  const double dt = 1.0 / 30;
  std::optional<uint32_t> spurious;
  bool gone = false;
  for (int f = 0; f < 40; ++f) {
    const double t = f * dt;
    std::vector<tv::Detection> dets{scene.detect(discs[0], t)};
    if (f == 15) {
      tv::Detection d;
      d.floor = {5.0f, 3.5f};
      d.image_point = {500, 350};
      d.box = {480, 330, 40, 40};
      dets.push_back(d);
    }
    const auto& set = tracker.update({scene.render(discs, t), f, t}, dets);
    {
      std::vector<cv::Point2d> gt;
      for (const auto& d : discs) gt.push_back(d.at(t));
      dump(set, gt);
    }
    for (const auto& tr : set.tracks) {
      if (std::hypot(tr.floor.x - 5.0, tr.floor.y - 3.5) < 0.5) {
        if (!spurious) spurious = tr.id;
        EXPECT_EQ(tr.state, tv::TrackState::Tentative) << "frame " << f;
      }
    }
    if (f > 15 && spurious) {
      gone = std::none_of(set.tracks.begin(), set.tracks.end(),
                          [&](const tv::Track& tr) { return tr.id == *spurious; });
    }
  }
  ASSERT_TRUE(spurious);
  EXPECT_TRUE(gone);
  EXPECT_EQ(tracker.tracks_started(), 2u);
}

TEST(VisionTracker, DoubtfulDetectionsKeepATrackButStartNone) {
  // birth_min_score 0.5: a disc first seen at score 0.9 then only at 0.3 stays one confirmed
  // track; a second disc only ever seen at 0.3 never gets one. With 0 both are tracks.
  for (const double min_score : {0.5, 0.0}) {
    Scene scene(6);
    const std::vector<Disc> discs{{{1.0, 1.0}, {0.6, 0.2}, 41}, {{4.5, 3.0}, {-0.5, 0.1}, 42}};
    tv::TrackerParams params;
    params.birth_min_score = min_score;
    tv::Tracker tracker(params, scale_calibration());
    const double dt = 1.0 / 30;
    const tv::TrackSet* last = nullptr;
    for (int f = 0; f < 45; ++f) {
      const double t = f * dt;
      std::vector<tv::Detection> dets{scene.detect(discs[0], t), scene.detect(discs[1], t)};
      if (f >= 5) dets[0].score = 0.3f;
      dets[1].score = 0.3f;
      last = &tracker.update({scene.render(discs, t), f, t}, dets);
    }
    const tv::Track* first = nearest_confirmed(*last, discs[0].at(44 * dt));
    const tv::Track* second = nearest_confirmed(*last, discs[1].at(44 * dt));
    ASSERT_NE(first, nullptr) << "birth_min_score " << min_score;
    EXPECT_EQ(first->id, 1u);
    if (min_score > 0) {
      EXPECT_EQ(second, nullptr);
      EXPECT_EQ(tracker.tracks_started(), 1u);
    } else {
      EXPECT_NE(second, nullptr);
      EXPECT_EQ(tracker.tracks_started(), 2u);
    }
  }
  tv::TrackerParams bad;
  bad.birth_min_score = 1.5;
  EXPECT_FALSE(tv::Tracker::validate(bad));
}

TEST(VisionTracker, LeavingTargetIsLostThenDeleted) {
  Scene scene(5);
  const std::vector<Disc> discs{{{4.5, 2.0}, {1.5, 0.0}, 41}};
  tv::TrackerParams params;
  tv::Tracker tracker(params, scale_calibration());
  const double dt = 1.0 / 30;
  uint32_t id = 0;
  int lost_frame = -1, deleted_frame = -1, left_frame = -1;
  for (int f = 0; f < 150; ++f) {
    const double t = f * dt;
    std::vector<tv::Detection> dets;
    if (in_view(discs[0].at(t))) {
      dets.push_back(scene.detect(discs[0], t));
    } else if (left_frame < 0) {
      left_frame = f;
    }
    const auto& set = tracker.update({scene.render(discs, t), f, t}, dets);
    {
      std::vector<cv::Point2d> gt;
      for (const auto& d : discs) gt.push_back(d.at(t));
      dump(set, gt);
    }
    if (f == 10) {
      ASSERT_EQ(set.tracks.size(), 1u);
      EXPECT_EQ(set.tracks[0].state, tv::TrackState::Confirmed);
      id = set.tracks[0].id;
    }
    if (id && lost_frame < 0 && !set.tracks.empty() &&
        set.tracks[0].state == tv::TrackState::Lost) {
      lost_frame = f;
    }
    if (id && lost_frame >= 0 && deleted_frame < 0 && set.tracks.empty()) deleted_frame = f;
  }
  ASSERT_GT(left_frame, 0);
  ASSERT_GE(lost_frame, left_frame);
  EXPECT_LE(lost_frame, left_frame + 3);  // out of the image: lost at once
  ASSERT_GT(deleted_frame, lost_frame);
  const double lost_for = (deleted_frame - left_frame) * dt;
  EXPECT_NEAR(lost_for, params.lost_timeout_s, 0.15);
  EXPECT_EQ(tracker.tracks_started(), 1u);
}

TEST(VisionTracker, ReacquiresALostTrackWithItsId) {
  Scene scene(6);
  const std::vector<Disc> discs{{{1.0, 2.0}, {0.8, 0.0}, 51}};
  tv::TrackerParams params;
  params.misses_to_lose = 5;
  tv::Tracker tracker(params, scale_calibration());
  const double dt = 1.0 / 30;
  IdLog log(1);
  bool saw_lost = false;
  for (int f = 0; f < 80; ++f) {
    const double t = f * dt;
    const bool gap = f >= 20 && f < 40;  // hidden and undetected for 20 frames
    std::vector<tv::Detection> dets;
    if (!gap) dets.push_back(scene.detect(discs[0], t));
    std::set<size_t> hide;
    if (gap) hide.insert(0);
    const auto& set = tracker.update({scene.render(discs, t, hide), f, t}, dets);
    {
      std::vector<cv::Point2d> gt;
      for (const auto& d : discs) gt.push_back(d.at(t));
      dump(set, gt);
    }
    if (!set.tracks.empty() && set.tracks[0].state == tv::TrackState::Lost) saw_lost = true;
    log.add(0, nearest_confirmed(set, discs[0].at(t)));
  }
  EXPECT_TRUE(saw_lost);
  EXPECT_EQ(log.ids[0].size(), 1u);
  EXPECT_EQ(tracker.tracks_started(), 1u);
}

TEST(VisionTracker, IrregularTimestamps) {
  Scene scene(7);
  const std::vector<Disc> discs{{{1.0, 1.0}, {1.1, 0.7}, 61}, {{5.5, 0.8}, {-0.7, 0.5}, 62}};
  tv::Tracker tracker({}, scale_calibration());
  IdLog log(discs.size());
  std::uniform_real_distribution<double> gap(0.01, 0.07);
  double t = 0;
  for (int f = 0; f < 80; ++f) {
    if (f > 0 && f != 40) t += gap(scene.rng());  // frame 40 repeats frame 39's timestamp
    std::vector<tv::Detection> dets;
    for (const auto& d : discs) dets.push_back(scene.detect(d, t));
    const auto& set = tracker.update({scene.render(discs, t), f, t}, dets);
    {
      std::vector<cv::Point2d> gt;
      for (const auto& d : discs) gt.push_back(d.at(t));
      dump(set, gt);
    }
    EXPECT_EQ(set.timestamp_s, t);
    EXPECT_EQ(set.frame_index, f);
    for (size_t i = 0; i < discs.size(); ++i) log.add(i, nearest_confirmed(set, discs[i].at(t)));
    if (f == 79) {
      for (size_t i = 0; i < discs.size(); ++i) {
        const tv::Track* tr = nearest_confirmed(set, discs[i].at(t));
        ASSERT_NE(tr, nullptr);
        const cv::Point2d v = discs[i].velocity;
        EXPECT_LT(std::hypot(tr->velocity.x - v.x, tr->velocity.y - v.y),
                  0.1 * std::hypot(v.x, v.y));
        EXPECT_LT(cv::norm(cv::Point2d(tr->floor) - discs[i].at(t)), 0.05);
      }
    }
  }
  for (size_t i = 0; i < discs.size(); ++i) EXPECT_EQ(log.ids[i].size(), 1u);
  EXPECT_EQ(tracker.tracks_started(), 2u);
}

TEST(VisionTracker, NoImageAndOddFramesDoNotCrash) {
  Scene scene(8);
  const std::vector<Disc> discs{{{2.0, 2.0}, {0.5, 0.0}, 71}};
  tv::Tracker tracker({}, scale_calibration());
  for (int f = 0; f < 20; ++f) {
    const double t = f / 30.0;
    cv::Mat img;
    if (f % 4 == 1) img = scene.render(discs, t);
    if (f % 4 == 2) img = cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(90));  // wrong size
    if (f % 4 == 3) img = cv::Mat(kH, kW, CV_32FC1, cv::Scalar::all(0.5));  // wrong type
    const auto& set =
        tracker.update({img, f, f == 7 ? std::nan("") : t}, {scene.detect(discs[0], t)});
    ASSERT_EQ(set.tracks.size(), 1u);
  }
  EXPECT_EQ(tracker.tracks().tracks[0].state, tv::TrackState::Confirmed);
}
