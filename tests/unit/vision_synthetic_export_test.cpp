// The synthetic camera's head points (GroundTruthPerson::head_centre, head_diameter_px), the
// labels of the head detector's training data: on the head the renderer drew, at its size.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include "support/synthetic_config.hpp"
#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;

namespace {

tv::SyntheticConfig config(std::string_view opts) {
  return throng::test::synthetic_config(opts);
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

// Straight down, the head's centre lies on the image line from the feet through the top of the
// head (the projection of a vertical), between the two; near the nadir the head is seen from
// above as its length by its width (0.185-0.21 by 0.145-0.165 m), at the scale of its centre.
TEST(SynthHeads, StraightDownBetweenFeetAndTopAtTheHeadsScale) {
  tv::SyntheticSource src(config("people=30,seed=7,width=480,height=360,frames=90,noise=0"));
  const tv::Calibration& cal = src.calibration();
  int near_nadir = 0, checked = 0;
  for (int i = 0; i < 90; ++i) {
    ASSERT_TRUE(src.next().has_value());
    for (const tv::GroundTruthPerson& g : src.ground_truth()) {
      const cv::Point2f feet = cal.floor_to_image(g.floor);
      const cv::Point2f top = g.head_image - feet, mid = g.head_centre - feet;
      const double len = std::hypot(top.x, top.y);
      if (len > 2) {
        EXPECT_NEAR((top.x * mid.y - top.y * mid.x) / len, 0, 0.05) << "off the vertical";
        const double along = (top.x * mid.x + top.y * mid.y) / (len * len);
        EXPECT_GT(along, 0.8) << g.id;
        EXPECT_LT(along, 0.97) << g.id;
      }
      ++checked;
      if (std::hypot(g.floor.x, g.floor.y) > 0.5) continue;
      ++near_nadir;
      const double ppm = cal.pixels_per_metre(g.floor, g.height_m - 0.115f);
      EXPECT_GT(g.head_diameter_px / ppm, 0.16) << g.id;
      EXPECT_LT(g.head_diameter_px / ppm, 0.19) << g.id;
    }
  }
  EXPECT_GT(checked, 600);
  EXPECT_GT(near_nadir, 5);
}

// A mast camera sees far people from the side, their heads standing clear above the shoulders
// against the floor: there the true mask's run through the head centre's row is the head's
// width, centred on the point, and the mask's top above the point is half the head away.
TEST(SynthHeads, CentreAndSizeMatchTheDrawnHead) {
  tv::SyntheticSource src(
      config("people=10,seed=4,width=640,height=360,frames=240,tilt=55,camera_height=4,fov=70,"
             "noise=0,shadow=0"));
  const tv::SyntheticConfig& c = src.config();
  const double focal = c.width * 0.5 / std::tan(c.fov_deg * M_PI / 360);
  std::vector<double> dx, width_ratio, top_ratio;
  for (int i = 0; i < 240; ++i) {
    ASSERT_TRUE(src.next().has_value());
    if (i % 4) continue;
    const cv::Mat& mask = src.true_mask();
    const auto& gt = src.ground_truth();
    for (const tv::GroundTruthPerson& g : gt) {
      const cv::Point2f hc = g.head_centre;
      const float d = g.head_diameter_px;
      if (!g.visible || d < 8) continue;
      // Seen at least 50 degrees from straight down: the shoulders are below the head's row.
      const double ray = c.tilt_deg + std::atan(((c.height - 1) * 0.5 - hc.y) / focal) * 180 / M_PI;
      if (ray < 50) continue;
      const cv::Rect2f around(hc.x - d, hc.y - d, 2 * d, 2 * d);
      if (around.x < 0 || around.y < 0 || around.x + around.width > static_cast<float>(c.width) ||
          around.y + around.height > static_cast<float>(c.height))
        continue;
      bool alone = true;
      for (const tv::GroundTruthPerson& o : gt)
        alone = alone && (o.id == g.id || !o.visible || (o.box & around).area() <= 0);
      if (!alone) continue;
      const int u = static_cast<int>(std::lround(hc.x)), v = static_cast<int>(std::lround(hc.y));
      ASSERT_EQ(mask.at<uint8_t>(v, u), 255) << "no person at the head centre, id " << g.id;
      int left = u, right = u, up = v;
      while (left > 0 && mask.at<uint8_t>(v, left - 1)) --left;
      while (right < c.width - 1 && mask.at<uint8_t>(v, right + 1)) ++right;
      while (up > 0 && mask.at<uint8_t>(up - 1, u)) --up;
      dx.push_back((left + right) * 0.5 - hc.x);
      width_ratio.push_back((right - left + 1) / static_cast<double>(d));
      top_ratio.push_back((hc.y - (up - 0.5)) / (d * 0.5));
    }
  }
  ASSERT_GT(dx.size(), 60u);
  std::vector<double> abs_dx(dx.size());
  std::transform(dx.begin(), dx.end(), abs_dx.begin(), [](double x) { return std::abs(x); });
  EXPECT_LT(median(abs_dx), 0.4);
  EXPECT_LT(*std::max_element(abs_dx.begin(), abs_dx.end()), 1.0);
  // The row's width is the head's, 0.155-0.2 m; the circle of the silhouette's area is a little
  // wider, the silhouette seen from the side being taller than wide.
  EXPECT_GT(median(width_ratio), 0.75);
  EXPECT_LT(median(width_ratio), 1.0);
  // The top half a head above the point (a little more, the head being tall); a point at the
  // top of the head (head_image) would put the top about 0.2 radii away.
  EXPECT_GT(median(top_ratio), 0.95);
  EXPECT_LT(median(top_ratio), 1.35);
}

// A wide mast view reaching behind the nadir: sizes stay finite, and a head in the view has one.
TEST(SynthHeads, EveryHeadInTheViewHasASize) {
  tv::SyntheticSource src(config("people=40,seed=2,frames=20,tilt=60,fov=100,camera_height=3"));
  int in_image = 0;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(src.next().has_value());
    for (const tv::GroundTruthPerson& g : src.ground_truth()) {
      EXPECT_TRUE(std::isfinite(g.head_diameter_px));
      EXPECT_GE(g.head_diameter_px, 0);
      const cv::Point2f hc = g.head_centre;
      if (hc.x >= 0 && hc.y >= 0 && hc.x < 640 && hc.y < 480 && g.visible) {
        ++in_image;
        EXPECT_GT(g.head_diameter_px, 2) << g.id;
      }
    }
  }
  EXPECT_GT(in_image, 100);
}
