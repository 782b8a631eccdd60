// The vision stage on real footage, scored against the hand-labelled head points of
// content/eval/ (throng-eval --prime 100 --gt-points, no camera file). Each clip asserts the
// floor measured when these tests were written (docs/vision.md has the figures), so a change
// that loses people on real video fails here. The clips live in ../shared/data beside the
// checkout; where they are absent the tests skip.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "throng/vision/evaluation.hpp"

namespace tv = throng::vision;
namespace fs = std::filesystem;

namespace {

fs::path data_dir() {
  if (const char* env = std::getenv("THRONG_SHARED_DATA")) return env;
  return fs::path(THRONG_SOURCE_DIR) / ".." / "shared" / "data";
}

struct Clip {
  const char* name;
  const char* video;   // under data_dir()
  const char* labels;  // under content/eval
  const char* detector;
  int labelled_frames;
  double min_f1;
  double max_count_mae;
};

class RealFootage : public ::testing::TestWithParam<Clip> {};

}  // namespace

TEST_P(RealFootage, HeadPointsHoldTheirMeasuredFloor) {
  const Clip clip = GetParam();
  const fs::path video = data_dir() / clip.video;
  if (!fs::exists(video)) GTEST_SKIP() << video << " is absent (../shared/data)";
  tv::EvalOptions options;
  options.source = "file:" + video.string();
  options.prime = 100;
  options.gt_points = fs::path(THRONG_SOURCE_DIR) / "content" / "eval" / clip.labels;
  options.config.detector = clip.detector;
  auto report = tv::evaluate(options);
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_TRUE(report->points.has_value());
  const tv::PointScore& p = *report->points;
  EXPECT_EQ(p.labelled_frames, clip.labelled_frames);
  EXPECT_GE(p.f1, clip.min_f1) << clip.name << ": precision " << p.precision << " recall "
                               << p.recall;
  EXPECT_LE(p.count_mae, clip.max_count_mae) << clip.name;
}

// Floors a little under the figures measured (docs/vision.md). The S-LBP detector on every
// labelled frame: plaza 0.72 / 9.7, shopping street 0.73 / 1.3, zebra crossing 0.24 / 0.3. The
// learned detector on the held-out frames only (the last third of each clip's labels, never
// trained on): plaza 0.977 / 0.1, shopping street 0.776 / 3.8, zebra crossing 0.820 / 1.6.
INSTANTIATE_TEST_SUITE_P(Clips, RealFootage,
                         ::testing::Values(Clip{"plaza", "plaza-overhead/plaza-first170.mp4",
                                                "plaza-first170.csv", "slbp", 23, 0.66, 12},
                                           Clip{"shopping", "street-overhead/shopping-street.mp4",
                                                "shopping-street.csv", "slbp", 15, 0.66, 4.5},
                                           Clip{"zebra", "street-overhead/zebra-crossing.mp4",
                                                "zebra-crossing.csv", "slbp", 15, 0.21, 5},
                                           Clip{"plaza_cnn", "plaza-overhead/plaza-first170.mp4",
                                                "plaza-first170.heldout.csv", "cnn", 8, 0.93, 1.5},
                                           Clip{"shopping_cnn",
                                                "street-overhead/shopping-street.mp4",
                                                "shopping-street.heldout.csv", "cnn", 5, 0.72, 5},
                                           Clip{"zebra_cnn", "street-overhead/zebra-crossing.mp4",
                                                "zebra-crossing.heldout.csv", "cnn", 5, 0.75, 4}),
                         [](const ::testing::TestParamInfo<Clip>& clip_info) {
                           return std::string(clip_info.param.name);
                         });

TEST(RealFootage, LabelsBeyondTheClipAreRefused) {
  const fs::path video = data_dir() / "street-overhead" / "shopping-street.mp4";
  if (!fs::exists(video)) GTEST_SKIP() << video << " is absent (../shared/data)";
  const fs::path labels = fs::temp_directory_path() / "throng_labels_beyond.csv";
  {
    std::ofstream out(labels);
    out << "frame,x,y,certain\n3,10,10,1\n41,20,20,1\n";
  }
  tv::EvalOptions options;
  options.source = "file:" + video.string();
  options.config.detector = "blobs";
  options.gt_points = labels;
  auto report = tv::evaluate(options);
  fs::remove(labels);
  ASSERT_FALSE(report);
  EXPECT_NE(report.error().message.find(":3: frame 41 is beyond the clip (41 frames)"),
            std::string::npos)
      << report.error().message;
}
