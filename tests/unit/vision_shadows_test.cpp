// Cast shadows out of the foreground (shadows.hpp): a darker copy of a textured floor goes, a
// person of another texture stays, and a band that cannot hold is refused.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "throng/vision/pipeline.hpp"
#include "throng/vision/shadows.hpp"

namespace tv = throng::vision;

TEST(VisionShadows, ShadowOnStripesGoesAPersonStays) {
  // A floor of black and white stripes (a zebra crossing).
  cv::Mat background(120, 160, CV_8UC3);
  for (int x = 0; x < background.cols; ++x)
    background.col(x).setTo((x / 10) % 2 ? cv::Scalar(230, 230, 230) : cv::Scalar(40, 40, 40));
  cv::Mat frame = background.clone();
  // Left: the floor in shadow (half the light, slightly bluer). Right: a person, a plain red
  // coat with a dark head.
  const cv::Rect shade(10, 20, 50, 80), person(100, 30, 30, 60);
  cv::Mat lit = background(shade), dark;
  lit.convertTo(dark, CV_8UC3, 0.45);
  dark += cv::Scalar(8, 2, 0);
  dark.copyTo(frame(shade));
  frame(person).setTo(cv::Scalar(40, 40, 150));
  cv::circle(frame, {115, 40}, 8, cv::Scalar(30, 30, 30), cv::FILLED);
  cv::Mat mask(frame.size(), CV_8UC1, cv::Scalar(0));
  mask(shade).setTo(255);
  mask(person).setTo(255);

  tv::ShadowParams params;
  params.enabled = true;
  tv::ShadowRemover remover(params);
  cv::Mat shadows;
  const int cleared = remover.apply(frame, background, mask, &shadows);
  const cv::Rect inner_shade(shade.x + 4, shade.y + 4, shade.width - 8, shade.height - 8);
  EXPECT_GT(cv::countNonZero(shadows(inner_shade)), 0.9 * inner_shade.area());
  EXPECT_LT(cv::countNonZero(mask(inner_shade)), 0.1 * inner_shade.area());
  EXPECT_GT(cv::countNonZero(mask(person)), 0.95 * person.area());
  EXPECT_EQ(cleared, cv::countNonZero(shadows));
  // Disabled: nothing is touched.
  cv::Mat again(frame.size(), CV_8UC1, cv::Scalar(255));
  tv::ShadowRemover off(tv::ShadowParams{});
  EXPECT_EQ(off.apply(frame, background, again), 0);
  EXPECT_EQ(cv::countNonZero(again), again.rows * again.cols);
}

TEST(VisionShadows, ABandThatCannotHoldIsAConfigErrorWithItsPointer) {
  auto config =
      tv::parse_vision_config(R"({"shadows": {"min_ratio": 0.9, "max_ratio": 0.5}})", "cfg.json");
  ASSERT_FALSE(config);
  EXPECT_EQ(config.error().message,
            "cfg.json: /shadows: min_ratio must be below max_ratio (the shadow band cannot hold)");
  auto unknown = tv::parse_vision_config(R"({"shadows": {"ratio": 0.9}})", "cfg.json");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("/shadows/ratio: unknown key"), std::string::npos);
  auto good = tv::parse_vision_config(R"({"shadows": {"enabled": true, "window_px": 9}})", "c");
  ASSERT_TRUE(good) << good.error().message;
  EXPECT_TRUE(good->shadows.enabled);
  EXPECT_EQ(good->shadows.window_px, 9);
}
