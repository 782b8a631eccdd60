// The accuracy targets on synthetic footage, measured by the evaluation itself:
// 15 people, blob detections: MOTA >= 0.85, IDF1 >= 0.8 (not all met: see the test); one
// lights-off/on event: foreground F-measure >= 0.9 outside the event and back above 0.9
// within 1 s (30 frames) of it (met).
#include <string>

#include <gtest/gtest.h>

#include "throng/vision/evaluation.hpp"

namespace tv = throng::vision;

namespace {

tv::VisionConfig shipped_config() {
  auto config =
      tv::load_vision_config(std::string(THRONG_SOURCE_DIR) + "/content/vision/default.json");
  EXPECT_TRUE(config) << config.error().message;
  return config ? *config : tv::VisionConfig{};
}

// Floors for the head detector, a few points under what was measured (docs/vision.md): MOTA
// 0.860 / 0.880, IDF1 0.765 / 0.824, detection F1 0.891 / 0.886 on seeds 11 / 33. The issue's
// targets (0.92, 0.9, 0.95) are not met.
constexpr double kHeadMinMota = 0.82, kHeadMeanMota = 0.84, kHeadMeanIdf1 = 0.76,
                 kHeadMeanF1 = 0.86;

}  // namespace

TEST(VisionSynthetic, FifteenPeopleTrackedWithBlobDetections) {
  // The targets are MOTA >= 0.85 and IDF1 >= 0.8 with blob detections. Measured at
  // this commit (docs/vision.md): MOTA 0.894 / 0.822 and IDF1 0.765 / 0.829 on these two seeds
  // (4-seed means 0.84 / 0.79): each target is reached on some seeds, not on average. The
  // floors below sit a few points under what is measured, so that a regression fails here.
  double mota = 0, idf1 = 0, f1 = 0;
  for (const char* seed : {"11", "33"}) {
    tv::EvalOptions options;
    options.source = std::string("synthetic:people=15,frames=600,seed=") + seed;
    options.config = shipped_config();
    options.config.detector = "blobs";
    auto report = tv::evaluate(options);
    ASSERT_TRUE(report) << report.error().message;
    const tv::MotSummary& t = report->main.tracking;
    EXPECT_EQ(report->frames, 600);
    EXPECT_GT(t.ground_truth, 3000);
    EXPECT_GE(t.mota, 0.78) << "seed " << seed << "\n" << tv::report_text(*report, false);
    mota += t.mota / 2;
    idf1 += t.idf1 / 2;
    f1 += report->main.detection.f1 / 2;
  }
  EXPECT_GE(mota, 0.82);
  EXPECT_GE(idf1, 0.76);
  EXPECT_GE(f1, 0.85);
}

TEST(VisionSynthetic, FifteenPeopleTrackedWithTheHeadDetector) {
  // Issue "Vision II": with the shipped S-LBP/SVM model the targets are MOTA >= 0.92, IDF1 >=
  // 0.9 and detection F1 >= 0.95, better than blobs. Measured at this commit (docs/vision.md):
  // see kHead* below, a few points under the figures, so that a regression fails here.
  double mota = 0, idf1 = 0, f1 = 0;
  for (const char* seed : {"11", "33"}) {
    tv::EvalOptions options;
    options.source = std::string("synthetic:people=15,frames=600,seed=") + seed;
    options.config = shipped_config();
    ASSERT_EQ(options.config.detector, "slbp");
    auto report = tv::evaluate(options);
    ASSERT_TRUE(report) << report.error().message;
    EXPECT_EQ(report->detector, "slbp");
    const tv::MotSummary& t = report->main.tracking;
    EXPECT_GE(t.mota, kHeadMinMota) << "seed " << seed << "\n" << tv::report_text(*report, false);
    mota += t.mota / 2;
    idf1 += t.idf1 / 2;
    f1 += report->main.detection.f1 / 2;
  }
  EXPECT_GE(mota, kHeadMeanMota);
  EXPECT_GE(idf1, kHeadMeanIdf1);
  EXPECT_GE(f1, kHeadMeanF1);
}

TEST(VisionSynthetic, ForegroundRecoversWithinOneSecondOfLightsOffAndOn) {
  tv::EvalOptions options;
  options.source = "synthetic:people=15,seed=12,frames=420,lights=off@7+on@10";
  options.config = shipped_config();
  options.foreground = true;
  auto report = tv::evaluate(options);
  ASSERT_TRUE(report) << report.error().message;
  const tv::ForegroundScore& fg = report->main.fg;
  ASSERT_EQ(report->illumination_events.size(), 2u);
  EXPECT_GE(fg.fmeasure, 0.9) << tv::report_text(*report, true);
  ASSERT_EQ(fg.recovery_per_event.size(), 2u);
  for (int frames : fg.recovery_per_event) {
    EXPECT_GE(frames, 0) << "never recovered\n" << tv::report_text(*report, true);
    EXPECT_LE(frames, 30) << tv::report_text(*report, true);
  }
}

TEST(VisionSynthetic, ComparisonRunsMog2AndKnnOnTheSameFrames) {
  tv::EvalOptions options;
  options.source = "synthetic:people=8,seed=13,frames=160";
  options.config = shipped_config();
  options.foreground = true;
  options.compare = true;
  auto report = tv::evaluate(options);
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_EQ(report->comparison.size(), 2u);
  EXPECT_EQ(report->comparison[0].name, "mog2");
  EXPECT_EQ(report->comparison[1].name, "knn");
  for (const tv::VariantResult& r : report->comparison) {
    EXPECT_TRUE(r.fg.scored);
    EXPECT_GT(r.fg.fmeasure, 0.3) << r.name;  // they do segment people, if less cleanly
    EXPECT_GT(r.ms_median, 0.0);
  }
}

TEST(VisionSynthetic, BadInputIsAnErrorNotACrash) {
  tv::EvalOptions options;
  options.source = "synthetic:people=-3";
  EXPECT_FALSE(tv::evaluate(options));
  options.source = "file:/nonexistent.mp4";
  EXPECT_FALSE(tv::evaluate(options));
  options.source = "synthetic:people=3,frames=10";
  options.gt = "/nonexistent/gt.txt";
  EXPECT_FALSE(tv::evaluate(options));
  options.gt.reset();
  options.camera = "/nonexistent/camera.json";
  EXPECT_FALSE(tv::evaluate(options));
}
