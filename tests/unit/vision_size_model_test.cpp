// The person-size model learnt from footage (size_model.hpp): a known upright camera is
// recovered from its people's feet-to-head streaks, bad data is refused with the reason.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "throng/vision/size_model.hpp"

namespace tv = throng::vision;

namespace {

// People of height 1.6-1.8 m at random floor points in view of `camera`, their streaks with
// pixel noise and the shoulder width seen across them; `outliers` of the set are random segments.
std::vector<tv::PersonObservation> people_seen(const tv::Calibration& camera, cv::Size image,
                                               int count, double outliers, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::normal_distribution<float> noise(0, 1.5f);
  std::vector<tv::PersonObservation> out;
  const auto w = static_cast<float>(image.width), h = static_cast<float>(image.height);
  while (static_cast<int>(out.size()) < count) {
    const cv::Point2f pixel(u(rng) * w, u(rng) * h);
    if (u(rng) < outliers) {
      const cv::Point2f other(u(rng) * w, u(rng) * h);
      out.push_back({pixel, other, 10 + 30 * u(rng)});
      continue;
    }
    // A region's near end is the near side of the feet, its far end the far side of the head
    // (SizeFitParams' offsets along the line from the nadir).
    const tv::SizeFitParams ends;
    const cv::Point2f feet = camera.image_to_floor(pixel);
    const cv::Point2f out_dir = feet * (1.f / std::max(1e-3f, static_cast<float>(cv::norm(feet))));
    const cv::Point2f floor = feet + out_dir * static_cast<float>(ends.feet_offset_m);
    const float height = 1.6f + 0.2f * u(rng);
    const cv::Point2f head =
        camera.floor_to_image(floor + out_dir * static_cast<float>(ends.head_radius_m), height);
    if (head.x < 0 || head.y < 0 || head.x >= w || head.y >= h) continue;
    const double ppm = camera.pixels_per_metre(floor, 1.45f);
    tv::PersonObservation o;
    o.end_a = pixel + cv::Point2f(noise(rng), noise(rng));
    o.end_b = head + cv::Point2f(noise(rng), noise(rng));
    if (u(rng) < 0.5f) std::swap(o.end_a, o.end_b);  // the fit does not know which end is which
    o.width_px = static_cast<float>(0.45 * ppm) * (0.9f + 0.2f * u(rng));
    out.push_back(o);
  }
  return out;
}

struct TrueCamera {
  double fov_deg, tilt_deg, height_m;
};

class SizeModelRecovers : public ::testing::TestWithParam<TrueCamera> {};

}  // namespace

TEST_P(SizeModelRecovers, NadirAndHeightOfAnUprightCamera) {
  const TrueCamera truth = GetParam();
  const cv::Size image(640, 480);
  const double focal = 320.0 / std::tan(0.5 * truth.fov_deg * CV_PI / 180.0);
  auto camera = tv::upright_camera(focal, truth.tilt_deg, truth.height_m, image);
  ASSERT_TRUE(camera) << camera.error().message;
  const auto seen = people_seen(*camera, image, 400, 0.2, 7);
  auto fit = tv::fit_size_model(seen, image);
  ASSERT_TRUE(fit) << fit.error().message;
  const cv::Point2d true_nadir(320, 240 + focal * std::tan(truth.tilt_deg * CV_PI / 180.0));
  EXPECT_LT(cv::norm(fit->nadir_px - true_nadir), 0.02 * image.width)
      << "nadir " << fit->nadir_px << " true " << true_nadir;
  EXPECT_NEAR(fit->camera_height_m, truth.height_m, 0.10 * truth.height_m);
  EXPECT_NEAR(fit->tilt_deg, truth.tilt_deg, 3.0);
  EXPECT_GT(fit->inlier_share, 0.5);  // 20 % are random segments; streaks near the nadir are short
  // The calibration it gives sees a 1.7 m person where the true camera does.
  const cv::Point2f feet(400, 300);
  const cv::Point2f head_true = camera->floor_to_image(camera->image_to_floor(feet), 1.7f);
  const cv::Point2f head_fit =
      fit->calibration.floor_to_image(fit->calibration.image_to_floor(feet), 1.7f);
  EXPECT_LT(cv::norm(head_true - head_fit), 3.0);
}

INSTANTIATE_TEST_SUITE_P(Tilts, SizeModelRecovers,
                         ::testing::Values(TrueCamera{90, 0, 4.5}, TrueCamera{70, 30, 6.0},
                                           TrueCamera{60, 50, 9.0}));

TEST(VisionSizeModel, TooFewPeopleIsRefusedWithTheCount) {
  auto camera = tv::upright_camera(400, 20, 5, cv::Size(640, 480));
  ASSERT_TRUE(camera);
  const auto seen = people_seen(*camera, cv::Size(640, 480), 12, 0, 3);
  auto fit = tv::fit_size_model(seen, cv::Size(640, 480));
  ASSERT_FALSE(fit);
  EXPECT_EQ(fit.error().message, "12 isolated people seen, the size model needs at least 40");
}

TEST(VisionSizeModel, StreaksNoUprightCameraExplainsAreRefused) {
  auto camera = tv::upright_camera(400, 20, 5, cv::Size(640, 480));
  ASSERT_TRUE(camera);
  auto seen = people_seen(*camera, cv::Size(640, 480), 300, 0, 5);
  // A camera rolled by 40 degrees: every streak turned about the image centre.
  const cv::Point2f c(320, 240);
  const float ca = std::cos(0.7f), sa = std::sin(0.7f);
  for (auto& o : seen) {
    for (cv::Point2f* p : {&o.end_a, &o.end_b}) {
      const cv::Point2f d = *p - c;
      *p = c + cv::Point2f(ca * d.x - sa * d.y, sa * d.x + ca * d.y);
    }
  }
  auto fit = tv::fit_size_model(seen, cv::Size(640, 480));
  ASSERT_FALSE(fit) << "tilt " << fit->tilt_deg << " agree " << fit->inlier_share;
  EXPECT_NE(fit.error().message.find("looks rolled"), std::string::npos) << fit.error().message;
}

TEST(VisionSizeModel, ElongatedRegionsBecomeObservations) {
  cv::Mat mask(300, 400, CV_8UC1, cv::Scalar(0));
  cv::ellipse(mask, cv::Point(100, 100), cv::Size(10, 40), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::circle(mask, cv::Point(220, 100), 20, cv::Scalar(255), cv::FILLED);  // round: not upright
  cv::ellipse(mask, cv::Point(390, 100), cv::Size(8, 40), 0, 0, 360, cv::Scalar(255),
              cv::FILLED);  // cut by the border
  std::vector<tv::PersonObservation> out;
  tv::collect_person_observations(mask, out);
  ASSERT_EQ(out.size(), 1u);
  const float top = std::min(out[0].end_a.y, out[0].end_b.y);
  const float bottom = std::max(out[0].end_a.y, out[0].end_b.y);
  EXPECT_NEAR(top, 62, 3);
  EXPECT_NEAR(bottom, 138, 3);
  EXPECT_NEAR(out[0].end_a.x, 100, 1);
  EXPECT_NEAR(out[0].width_px, 20, 3);
}
