// The background when people are on the floor while the model trains, and a person who stands
// still for a minute, on the synthetic camera (its floor is known without people).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "throng/vision/codebook.hpp"
#include "throng/vision/pipeline.hpp"
#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;

namespace {

tv::SyntheticConfig config(const std::string& opts) {
  auto r = tv::parse_synthetic_options(opts);
  EXPECT_TRUE(r) << r.error().message;
  return r ? *r : tv::SyntheticConfig{};
}

// Share of the pixels that show the floor in at least half of the training frames whose learnt
// background is more than 40 grey levels (summed over the channels) away from the empty floor.
double wrong_background_share(const std::string& opts) {
  tv::SyntheticSource crowd(config("people=60,speed=0.9," + opts));
  tv::SyntheticSource empty(config("people=0," + opts));
  const cv::Size size(crowd.info().width, crowd.info().height);
  tv::CodebookParams params;
  params.training_frames = 150;
  tv::CodebookModel model(size, params);
  cv::Mat mask, covered(size, CV_32F, cv::Scalar(0)), one;
  for (int i = 0; i < params.training_frames; ++i) {
    auto f = crowd.next();
    if (!f || !model.apply(f->image, mask)) return 1;
    crowd.true_mask().convertTo(one, CV_32F, 1.0 / 255);
    covered += one;
  }
  auto floor = empty.next();
  if (!floor) return 1;
  const cv::Mat mostly_floor = covered <= 0.5 * params.training_frames;
  cv::Mat diff, grey;
  cv::absdiff(model.background_image(), floor->image, diff);
  cv::transform(diff, grey, cv::Matx13f(1, 1, 1));
  return cv::countNonZero((grey > 40) & mostly_floor) /
         std::max(1.0, static_cast<double>(cv::countNonZero(mostly_floor)));
}

// One pixel's history, the same over a small image: `floor` grey, `person` a dark blue.
cv::Mat flat(cv::Vec3b colour) {
  return cv::Mat(8, 8, CV_8UC3, cv::Scalar(colour[0], colour[1], colour[2]));
}
const cv::Vec3b kFloor(150, 152, 155), kPerson(90, 40, 30);

// Trains on `frames` (true: the person), then classifies the person and the floor; returns
// whether the person is foreground and the floor background.
std::pair<bool, bool> after_training(const std::vector<bool>& frames, float min_share,
                                     tv::CodebookBackend backend) {
  tv::CodebookParams params;
  params.training_frames = static_cast<int>(frames.size());
  params.training_min_share = min_share;
  params.backend = backend;
  tv::CodebookModel model({8, 8}, params);
  if (model.backend() != backend) return {false, false};
  cv::Mat mask;
  for (bool person : frames)
    if (!model.apply(flat(person ? kPerson : kFloor), mask)) return {false, false};
  bool person_fg = model.apply(flat(kPerson), mask) && cv::countNonZero(mask) == 64;
  const bool floor_bg = model.apply(flat(kFloor), mask) && cv::countNonZero(mask) == 0;
  return {person_fg, floor_bg};
}

class TrainingRule : public ::testing::TestWithParam<tv::CodebookBackend> {
protected:
  void SetUp() override {
    if (GetParam() == tv::CodebookBackend::Gpu) {
      tv::CodebookParams p;
      p.backend = tv::CodebookBackend::Gpu;
      if (tv::CodebookModel({8, 8}, p).backend() != tv::CodebookBackend::Gpu)
        GTEST_SKIP() << "no OpenGL 4.3 compute context here: the CPU rule is tested";
    }
  }
};

}  // namespace

// People of one look pass every fifth frame (a stream of dark coats): their word's negative run
// is short, so Kim's rule keeps it and such a person is never seen again; the share rule
// prunes it (a fifth of the frames < a quarter) and keeps the floor.
TEST_P(TrainingRule, FrequentPassersAreNotLearnt) {
  std::vector<bool> frames(100);
  for (size_t i = 0; i < frames.size(); ++i) frames[i] = i % 5 == 0;
  const auto [kim_person, kim_floor] = after_training(frames, 0, GetParam());
  EXPECT_FALSE(kim_person) << "Kim's rule alone learns the passers";
  EXPECT_TRUE(kim_floor);
  const auto [person, floor] = after_training(frames, 0.25f, GetParam());
  EXPECT_TRUE(person);
  EXPECT_TRUE(floor);
}

// Someone stands on the pixel for 45 of 100 training frames: the floor, seen in more than half,
// is the background; the person is not.
TEST_P(TrainingRule, FloorSeenInHalfTheFramesIsTheBackground) {
  std::vector<bool> frames(100, false);
  for (size_t i = 30; i < 75; ++i) frames[i] = true;
  const auto [person, floor] = after_training(frames, 0.25f, GetParam());
  EXPECT_TRUE(person);
  EXPECT_TRUE(floor);
}

// A pixel no word explains a quarter of the time (the floor 23 of 100 frames, four looks of
// 18-20 each, all five in the codebook's slots): its most frequent word, the floor, stays, the
// rest go.
TEST_P(TrainingRule, TheMostFrequentWordStaysWhateverItsShare) {
  tv::CodebookParams params;
  params.training_frames = 100;
  params.max_codewords = 6;
  params.backend = GetParam();
  tv::CodebookModel model({8, 8}, params);
  ASSERT_EQ(model.backend(), GetParam());
  const cv::Vec3b looks[4] = {{200, 40, 40}, {40, 200, 40}, {20, 20, 20}, {240, 240, 60}};
  cv::Mat mask;
  for (int i = 0; i < 100; ++i) {
    // The floor every fifth frame and three more, the looks in turn between.
    const bool floor = i % 5 == 0 || i == 1 || i == 51 || i == 99;
    ASSERT_TRUE(model.apply(flat(floor ? kFloor : looks[i % 5 - 1]), mask));
  }
  ASSERT_TRUE(model.apply(flat(kFloor), mask));
  EXPECT_EQ(cv::countNonZero(mask), 0) << "the floor is the background";
  ASSERT_TRUE(model.apply(flat(looks[1]), mask));
  EXPECT_EQ(cv::countNonZero(mask), 64) << "a look seen in a fifth of the frames is not";
}

INSTANTIATE_TEST_SUITE_P(Backends, TrainingRule,
                         ::testing::Values(tv::CodebookBackend::Cpu, tv::CodebookBackend::Gpu),
                         [](const ::testing::TestParamInfo<tv::CodebookBackend>& b) {
                           return std::string(tv::to_string(b.param));
                         });

// A dense crowd walks through the whole training (a quarter of the floor covered on average,
// some spots most of the time): wherever the floor shows in at least half of the frames, the
// background is the floor.
TEST(VisionBackgroundTraining, CrowdPresentWhileTrainingLeavesTheFloor) {
  EXPECT_LT(wrong_background_share("seed=5,width=320,height=240,noise=2,shadow=0"), 0.01);
}

// A person walks in and stands still for 70 s: a minute into it, the stage still sees them
// (neither the cache nor the auxiliary codebook has made them floor).
TEST(VisionBackgroundTraining, StandingPersonIsNotFloorWithinAMinute) {
  const double fps = 10;
  tv::SyntheticSource source(
      config("people=1,seed=4,width=320,height=240,fps=10,empty=2,standstill=1,stop_min=70,"
             "stop_max=70,shadow=0"));
  tv::VisionConfig vc;
  vc.detector = "blobs";
  vc.codebook.training_frames = 15;  // the empty floor, before they walk in
  auto pipeline = tv::Pipeline::create(source.calibration(), vc, {320, 240});
  ASSERT_TRUE(pipeline) << pipeline.error().message;
  cv::Point2f last_floor(1e9f, 1e9f);
  int still_frames = 0, checked = 0;
  for (int i = 0; i < static_cast<int>(fps * 100) && checked < 5; ++i) {
    auto f = source.next();
    ASSERT_TRUE(f);
    ASSERT_TRUE(pipeline->process(*f));
    const auto& gt = source.ground_truth();
    if (gt.empty() || !gt[0].visible || gt[0].visibility < 0.5f) {
      still_frames = 0;
      continue;
    }
    const cv::Point2f p = gt[0].floor;
    still_frames =
        std::hypot(p.x - last_floor.x, p.y - last_floor.y) < 1e-4f ? still_frames + 1 : 0;
    last_floor = p;
    if (still_frames < fps * 60) continue;
    // A minute standing: most of the person is still foreground.
    const cv::Mat& truth = source.true_mask();
    cv::Mat both;
    cv::bitwise_and(truth, pipeline->foreground(), both);
    const double seen = cv::countNonZero(both) / std::max(1.0, double(cv::countNonZero(truth)));
    EXPECT_GT(seen, 0.6) << "frame " << i << ", " << still_frames / fps << " s standing";
    ++checked;
  }
  EXPECT_EQ(checked, 5) << "the person never stood a minute in view";
}
