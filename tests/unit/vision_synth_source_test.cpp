// The synthetic camera against its own ground truth: determinism, masks inside boxes, boxes
// where the true camera puts the people, perspective lean, illumination events, end of stream.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <opencv2/imgproc.hpp>

#include "support/synthetic_config.hpp"
#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;

namespace {

tv::SyntheticConfig config(std::string_view opts) {
  return throng::test::synthetic_config(opts);
}

bool same_gt(const std::vector<tv::GroundTruthPerson>& a,
             const std::vector<tv::GroundTruthPerson>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || a[i].box != b[i].box || a[i].floor != b[i].floor ||
        a[i].head_image != b[i].head_image || a[i].visible != b[i].visible)
      return false;
  }
  return true;
}

double mean_brightness(const cv::Mat& bgr) {
  const cv::Scalar m = cv::mean(bgr);
  return (m[0] + m[1] + m[2]) / 3;
}

bool contains(const cv::Rect2f& box, float x, float y, float tol) {
  return x >= box.x - tol && x <= box.x + box.width + tol && y >= box.y - tol &&
         y <= box.y + box.height + tol;
}

}  // namespace

TEST(SynthSource, InfoAndTimestamps) {
  tv::SyntheticSource src(config("people=3,width=320,height=240,fps=25,frames=5"));
  EXPECT_EQ(src.info().width, 320);
  EXPECT_EQ(src.info().height, 240);
  EXPECT_DOUBLE_EQ(src.info().fps, 25);
  EXPECT_EQ(src.info().uri.rfind("synthetic:", 0), 0u) << src.info().uri;
  EXPECT_TRUE(src.ground_truth().empty());
  for (int i = 0; i < 5; ++i) {
    auto f = src.next();
    ASSERT_TRUE(f.has_value()) << f.error().message;
    EXPECT_EQ(f->index, i);
    EXPECT_DOUBLE_EQ(f->timestamp_s, i / 25.0);
    EXPECT_EQ(f->image.type(), CV_8UC3);
    EXPECT_EQ(f->image.size(), cv::Size(320, 240));
  }
  auto end = src.next();
  ASSERT_FALSE(end.has_value());
  EXPECT_EQ(end.error().code, tv::ErrorCode::EndOfStream);
  EXPECT_FALSE(src.next().has_value());  // stays at the end
}

TEST(SynthSource, FramesAreOwnedByTheCaller) {
  tv::SyntheticSource src(config("people=5,width=160,height=120"));
  auto a = src.next();
  ASSERT_TRUE(a.has_value());
  const cv::Mat copy = a->image.clone();
  auto b = src.next();
  ASSERT_TRUE(b.has_value());
  EXPECT_NE(a->image.data, b->image.data);
  EXPECT_EQ(cv::norm(a->image, copy, cv::NORM_INF), 0);
}

TEST(SynthSource, DeterministicForASeed) {
  const std::string opts = "people=10,seed=5,width=320,height=240,frames=40,lights=off@0.5";
  tv::SyntheticSource a(config(opts)), b(config(opts));
  tv::SyntheticSource c(config("people=10,seed=6,width=320,height=240,frames=40,lights=off@0.5"));
  int differ = 0;
  for (int i = 0; i < 40; ++i) {
    auto fa = a.next(), fb = b.next(), fc = c.next();
    ASSERT_TRUE(fa && fb && fc);
    ASSERT_EQ(cv::norm(fa->image, fb->image, cv::NORM_INF), 0) << "frame " << i;
    ASSERT_EQ(cv::norm(a.true_mask(), b.true_mask(), cv::NORM_INF), 0) << "frame " << i;
    ASSERT_TRUE(same_gt(a.ground_truth(), b.ground_truth())) << "frame " << i;
    if (cv::norm(fa->image, fc->image, cv::NORM_L1) > 0) ++differ;
  }
  EXPECT_EQ(differ, 40);
}

TEST(SynthSource, PeopleZero) {
  tv::SyntheticSource src(config("people=0,width=160,height=120,frames=3"));
  for (int i = 0; i < 3; ++i) {
    auto f = src.next();
    ASSERT_TRUE(f.has_value());
    EXPECT_TRUE(src.ground_truth().empty());
    EXPECT_EQ(cv::countNonZero(src.true_mask()), 0);
    EXPECT_GT(mean_brightness(f->image), 30);  // a floor, not a black frame
  }
  EXPECT_FALSE(src.next().has_value());
}

// Every person pixel lies in a visible person's box, every visible person has pixels in its
// box, and the true camera maps each person's floor and head to where the box is.
TEST(SynthSource, MaskBoxesAndCameraAgree) {
  tv::SyntheticSource src(config("people=15,seed=3,frames=60,groups=0.4"));
  const tv::Calibration& cal = src.calibration();
  const cv::Size size(src.info().width, src.info().height);
  ASSERT_EQ(cal.image_size(), size);
  int checked_full = 0, visible_total = 0;
  for (int i = 0; i < 60; ++i) {
    auto f = src.next();
    ASSERT_TRUE(f.has_value());
    const cv::Mat& mask = src.true_mask();
    ASSERT_EQ(mask.type(), CV_8UC1);
    ASSERT_EQ(mask.size(), size);
    const auto& gt = src.ground_truth();
    ASSERT_LE(gt.size(), 15u);  // everyone in the scene, visible or not (some between exits)
    ASSERT_GE(gt.size(), 10u);
    std::set<uint32_t> ids;
    for (const auto& g : gt) ids.insert(g.id);
    EXPECT_EQ(ids.size(), gt.size());
    if (i % 6 == 0) {
      for (int v = 0; v < mask.rows; ++v) {
        for (int u = 0; u < mask.cols; ++u) {
          const uint8_t m = mask.at<uint8_t>(v, u);
          ASSERT_TRUE(m == 0 || m == 255);
          if (!m) continue;
          bool inside = false;
          for (const auto& g : gt)
            inside = inside || (g.visible && contains(g.box, float(u), float(v), 0));
          ASSERT_TRUE(inside) << "frame " << i << " pixel " << u << "," << v;
        }
      }
    }
    for (const auto& g : gt) {
      if (!g.visible) continue;
      ++visible_total;
      ASSERT_GT(g.box.area(), 0);
      // Pixels whose centres lie in the box.
      const int x0 = static_cast<int>(std::ceil(g.box.x));
      const int y0 = static_cast<int>(std::ceil(g.box.y));
      const int x1 = static_cast<int>(std::floor(g.box.x + g.box.width));
      const int y1 = static_cast<int>(std::floor(g.box.y + g.box.height));
      const cv::Rect roi =
          cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & cv::Rect(0, 0, size.width, size.height);
      ASSERT_GT(cv::countNonZero(mask(roi)), 0) << "frame " << i << " id " << g.id;
      EXPECT_GE(g.height_m, 1.55f);
      EXPECT_LE(g.height_m, 1.95f);
      // The true camera: feet and head where the renderer put them.
      const cv::Point2f feet = cal.floor_to_image(g.floor);
      const cv::Point2f head = cal.floor_to_image(g.floor, g.height_m);
      EXPECT_NEAR(head.x, g.head_image.x, 0.05) << g.id;
      EXPECT_NEAR(head.y, g.head_image.y, 0.05) << g.id;
      const cv::Point2f back = cal.image_to_floor(g.head_image, g.height_m);
      EXPECT_NEAR(back.x, g.floor.x, 1e-3);
      EXPECT_NEAR(back.y, g.floor.y, 1e-3);
      if (g.visibility >= 1) {
        ++checked_full;
        EXPECT_TRUE(contains(g.box, feet.x, feet.y, 2)) << "frame " << i << " id " << g.id;
        EXPECT_TRUE(contains(g.box, g.head_image.x, g.head_image.y, 2))
            << "frame " << i << " id " << g.id;
        // A person is a person-sized box: 0.3-1.5 m across at the floor's scale.
        const double ppm = cal.pixels_per_metre(g.floor);
        EXPECT_GT(std::max(g.box.width, g.box.height), 0.3 * ppm) << g.id;
        EXPECT_LT(std::max(g.box.width, g.box.height), 2.5 * ppm) << g.id;
      }
    }
  }
  EXPECT_GT(checked_full, 200);
  EXPECT_GT(visible_total, 400);
}

// A tilted camera (a mast looking obliquely at the floor): its calibration images the feet and
// the head where the renderer put them, people nearer the camera are larger, and its people
// stand upright in the image (the head above the feet).
TEST(SynthSource, TiltedCameraAgreesWithItsCalibration) {
  tv::SyntheticSource src(config("people=15,seed=3,frames=90,tilt=45,camera_height=6,fov=70"));
  const tv::Calibration& cal = src.calibration();
  EXPECT_DOUBLE_EQ(cal.geometry().height_m, 6);
  const cv::Point2f nadir = cal.floor_to_image(cal.geometry().nadir);
  // Below the image: 240 + f tan(45 deg) with f = 320 / tan(35 deg).
  EXPECT_NEAR(nadir.y, 239.5 + 320 / std::tan(35 * M_PI / 180), 1.0);
  int checked = 0, upright = 0;
  double near_h = 0, far_h = 0;
  int near_n = 0, far_n = 0;
  for (int i = 0; i < 90; ++i) {
    ASSERT_TRUE(src.next().has_value());
    for (const auto& g : src.ground_truth()) {
      if (!g.visible || g.visibility < 1) continue;
      ++checked;
      const cv::Point2f feet = cal.floor_to_image(g.floor);
      const cv::Point2f head = cal.floor_to_image(g.floor, g.height_m);
      EXPECT_NEAR(head.x, g.head_image.x, 0.05) << g.id;
      EXPECT_NEAR(head.y, g.head_image.y, 0.05) << g.id;
      EXPECT_TRUE(contains(g.box, feet.x, feet.y, 2)) << "frame " << i << " id " << g.id;
      upright += g.head_image.y < feet.y - 5;
      if (feet.y > 300) near_h += g.box.width, ++near_n;
      if (feet.y < 180) far_h += g.box.width, ++far_n;
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(upright, checked * 9 / 10);
  ASSERT_GT(near_n, 5);
  ASSERT_GT(far_n, 5);
  EXPECT_GT(near_h / near_n, 1.3 * far_h / far_n) << "nearer people look wider";
}

// A zebra floor is black and white bands; hard shadows (shadow_softness=0) have edges about a
// pixel wide where soft ones blur over several.
TEST(SynthSource, ZebraFloorAndHardShadows) {
  tv::SyntheticSource zebra(config("people=0,seed=4,noise=0,frames=1,floor=zebra"));
  auto z = zebra.next();
  ASSERT_TRUE(z);
  cv::Mat grey;
  cv::cvtColor(z->image, grey, cv::COLOR_BGR2GRAY);
  const double dark = cv::countNonZero(grey < 90) / static_cast<double>(grey.total());
  const double light = cv::countNonZero(grey > 170) / static_cast<double>(grey.total());
  EXPECT_GT(dark, 0.3);
  EXPECT_GT(light, 0.3);

  // Partially shadowed pixels (the penumbra) against fully shadowed ones.
  const auto penumbra_share = [](const std::string& softness) {
    const std::string base =
        "seed=9,noise=0,frames=1,shadow=0.5,light_elevation=20,"
        "shadow_softness=" +
        softness;
    tv::SyntheticSource empty(config("people=0," + base)), full(config("people=8," + base));
    auto fe = empty.next(), ff = full.next();
    if (!fe || !ff) return -1.0;
    const cv::Mat& mask = full.true_mask();
    int partial = 0, umbra = 0;
    for (int v = 0; v < mask.rows; ++v) {
      for (int u = 0; u < mask.cols; ++u) {
        if (mask.at<uint8_t>(v, u)) continue;
        const cv::Vec3b a = fe->image.at<cv::Vec3b>(v, u), b = ff->image.at<cv::Vec3b>(v, u);
        const double r = (b[0] + b[1] + b[2] + 1.0) / (a[0] + a[1] + a[2] + 1.0);
        if (r < 0.55)
          ++umbra;
        else if (r < 0.95)
          ++partial;
      }
    }
    return umbra > 0 ? static_cast<double>(partial) / umbra : -1.0;
  };
  const double hard = penumbra_share("0"), soft = penumbra_share("1");
  ASSERT_GT(hard, 0);
  ASSERT_GT(soft, 0);
  EXPECT_LT(hard, 0.5 * soft) << "hard " << hard << " soft " << soft;
}

// Shadows darken the floor but are not people.
TEST(SynthSource, ShadowsAreDarkerFloorNotMask) {
  const std::string base = "seed=9,noise=0,frames=2,shadow=0.35,light_elevation=45";
  tv::SyntheticSource empty(config("people=0," + base)), full(config("people=12," + base));
  auto fe = empty.next(), ff = full.next();
  ASSERT_TRUE(fe && ff);
  const cv::Mat& mask = full.true_mask();
  int shadow_px = 0, brighter = 0;
  for (int v = 0; v < mask.rows; ++v) {
    for (int u = 0; u < mask.cols; ++u) {
      if (mask.at<uint8_t>(v, u)) continue;
      const cv::Vec3b a = fe->image.at<cv::Vec3b>(v, u), b = ff->image.at<cv::Vec3b>(v, u);
      const int sa = a[0] + a[1] + a[2], sb = b[0] + b[1] + b[2];
      if (sb < sa * 0.8) ++shadow_px;
      if (sb > sa + 6) ++brighter;  // anti-aliased person edges only
    }
  }
  EXPECT_GT(shadow_px, 12 * 300) << "each person casts a shadow of at least ~300 px";
  EXPECT_LT(brighter, cv::countNonZero(mask) / 4);
}

// The perspective lean (head image point minus feet image point) points away from the nadir
// and grows with the distance from it.
TEST(SynthSource, LeanGrowsAwayFromTheNadir) {
  tv::SyntheticSource src(config("people=15,seed=11,frames=90,cx=0.5,cy=-0.3"));
  const tv::Calibration& cal = src.calibration();
  const cv::Point2f nadir_img = cal.floor_to_image(cv::Point2f(0.5f, -0.3f));
  double near_sum = 0, far_sum = 0;
  int near_n = 0, far_n = 0;
  for (int i = 0; i < 90; ++i) {
    ASSERT_TRUE(src.next().has_value());
    for (const auto& g : src.ground_truth()) {
      if (!g.visible) continue;
      const cv::Point2f feet = cal.floor_to_image(g.floor);
      const cv::Point2f lean = g.head_image - feet;
      const cv::Point2f out = feet - nadir_img;
      const double r = std::hypot(g.floor.x - 0.5, g.floor.y + 0.3);
      if (r > 0.5) {
        EXPECT_GT(lean.dot(out), 0) << "lean towards the nadir at r = " << r;
      }
      const double len = std::hypot(lean.x, lean.y) / g.height_m;
      if (r < 1.0) near_sum += len, ++near_n;
      if (r > 2.5) far_sum += len, ++far_n;
    }
  }
  ASSERT_GT(near_n, 10);
  ASSERT_GT(far_n, 10);
  EXPECT_GT(far_sum / far_n, 3 * (near_sum / near_n));
  EXPECT_GT(far_sum / far_n, 40);  // pixels per metre of height, 2.5+ m out with a 90 degree lens
}

// Lights off at 1 s, on at 2 s: the frame brightness drops by about off_gain at frame 30 and
// comes back at frame 60.
TEST(SynthSource, LightsOffAndOn) {
  tv::SyntheticSource src(
      config("people=8,seed=2,width=320,height=240,fps=30,frames=75,lights=off@1+on@2,"
             "off_gain=0.45,off_gradient=0.15"));
  EXPECT_EQ(src.illumination_event_frames(), (std::vector<int64_t>{30, 60}));
  std::vector<double> m;
  while (auto f = src.next()) m.push_back(mean_brightness(f->image));
  ASSERT_EQ(m.size(), 75u);
  EXPECT_NEAR(m[30] / m[29], 0.45, 0.03);
  EXPECT_NEAR(m[45] / m[29], 0.45, 0.04);
  EXPECT_NEAR(m[60] / m[59], 1 / 0.45, 0.15);
  EXPECT_NEAR(m[61] / m[29], 1, 0.04);
  EXPECT_NEAR(m[29] / m[28], 1, 0.02);  // nothing sudden elsewhere
  EXPECT_NEAR(m[31] / m[30], 1, 0.02);
}

TEST(SynthSource, EventFramesWithinAFiniteStream) {
  tv::SyntheticSource a(config("fps=10,frames=50,lights=off@2+on@2+off@3+off@4+on@9"));
  // off@2 and on@2 cancel out; off@4 changes nothing; on@9 is after the end.
  EXPECT_EQ(a.illumination_event_frames(), (std::vector<int64_t>{30}));
  tv::SyntheticSource b(config("fps=10,lights=off@0.25"));
  EXPECT_EQ(b.illumination_event_frames(), (std::vector<int64_t>{3}));
}

TEST(SynthSource, SlowDrift) {
  tv::SyntheticSource src(
      config("people=0,width=160,height=120,fps=10,drift=0.2,drift_period=4,"
             "noise=0"));
  std::vector<double> m;
  for (int i = 0; i < 40; ++i) m.push_back(mean_brightness(src.next()->image));
  // Peak at t = 1 s (frame 10), trough at 3 s (frame 30); gentle frame to frame.
  EXPECT_GT(m[10] / m[0], 1.15);
  EXPECT_LT(m[30] / m[0], 0.85);
  for (size_t i = 1; i < m.size(); ++i) EXPECT_NEAR(m[i] / m[i - 1], 1, 0.06) << i;
}

TEST(SynthSource, NoiseIsPerFrame) {
  tv::SyntheticSource src(config("people=0,width=160,height=120,noise=4"));
  auto a = src.next(), b = src.next();
  ASSERT_TRUE(a && b);
  cv::Mat fa, fb;
  a->image.convertTo(fa, CV_32F);
  b->image.convertTo(fb, CV_32F);
  const cv::Mat diff = fa - fb;
  cv::Scalar mean, sd;
  cv::meanStdDev(diff.reshape(1), mean, sd);
  EXPECT_NEAR(mean[0], 0, 0.3);
  EXPECT_NEAR(sd[0], 4 * std::sqrt(2.0), 1.0);  // two independent draws of sigma 4
}

// People walk in and out (new ids), some stand still for a while, groups walk side by side.
TEST(SynthSource, EnterLeaveStandAndGroups) {
  tv::SyntheticSource src(
      config("people=8,seed=4,width=160,height=120,fps=10,frames=600,groups=0.5,"
             "standstill=0.5,stop_min=2,stop_max=4,noise=0,shadow=0"));
  std::map<uint32_t, std::vector<cv::Point2f>> track;  // visible positions, per id
  std::map<uint32_t, int> first_visible;
  uint32_t max_id = 0;
  int pair_frames = 0;
  int frame = 0;
  while (auto f = src.next()) {
    const auto& gt = src.ground_truth();
    for (const auto& g : gt) {
      max_id = std::max(max_id, g.id);
      if (!g.visible) continue;
      if (!first_visible.count(g.id)) first_visible[g.id] = frame;
      track[g.id].push_back(g.floor);
    }
    for (size_t a = 0; a < gt.size(); ++a)
      for (size_t b = a + 1; b < gt.size(); ++b)
        if (gt[a].visible && gt[b].visible && cv::norm(gt[a].floor - gt[b].floor) < 0.9)
          ++pair_frames;
    ++frame;
  }
  EXPECT_GT(max_id, 30u) << "people keep entering over a minute";
  int late_entries = 0;
  for (auto [id, f0] : first_visible) late_entries += f0 > 50;
  EXPECT_GT(late_entries, 20);
  // Someone stood still: within 5 cm for 1.5 s while visible.
  int standers = 0;
  for (const auto& [id, pts] : track) {
    for (size_t i = 0; i + 15 < pts.size(); ++i) {
      if (cv::norm(pts[i] - pts[i + 15]) < 0.05) {
        ++standers;
        break;
      }
    }
  }
  EXPECT_GE(standers, 3);
  EXPECT_GT(pair_frames, 300) << "groups walk side by side";
}

TEST(SynthSource, RealtimePacesAtFps) {
  tv::SyntheticSource src(config("people=2,width=64,height=48,fps=50,frames=6,realtime=1"));
  const auto t0 = std::chrono::steady_clock::now();
  while (src.next()) {
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 5 / 50.0 - 0.002);
}

TEST(SynthSource, MotLinesForAFrame) {
  tv::SyntheticSource src(config("people=4,width=320,height=240,frames=1"));
  ASSERT_TRUE(src.next().has_value());
  std::ostringstream s;
  for (const auto& g : src.ground_truth()) tv::write_mot_line(s, 0, g);
  std::istringstream in(s.str());
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    EXPECT_EQ(line.rfind("1,", 0), 0u) << line;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 9) << line;
  }
  EXPECT_EQ(n, 4);
}

TEST(SynthSource, OutOfRangeConfigIsClamped) {
  tv::SyntheticConfig c;
  c.people = -3;
  c.width = 2;
  c.fps = -1;
  tv::SyntheticSource src(c);
  auto f = src.next();
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->image.cols, 16);
  EXPECT_TRUE(src.ground_truth().empty());
}

// empty=S: nobody in the view for S seconds (a background model's training), then people walk
// in from the edges.
TEST(SynthSource, EmptyStartThenPeopleWalkIn) {
  tv::SyntheticSource src(config("people=6,seed=8,width=160,height=120,fps=10,frames=150,empty=3"));
  int visible_before = 0, visible_after = 0;
  while (auto f = src.next()) {
    int n = 0;
    for (const auto& g : src.ground_truth()) n += g.visible;
    (f->index < 30 ? visible_before : visible_after) += n;
    if (f->index < 30) {
      EXPECT_EQ(cv::countNonZero(src.true_mask()), 0) << f->index;
    }
  }
  EXPECT_EQ(visible_before, 0);
  EXPECT_GT(visible_after, 6 * 30);
}
