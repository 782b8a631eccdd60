// Training patches of the head-and-shoulders detector: counts and sizes, determinism and
// independence of the counts, every kind of negative, the perspective segment honoured, heads
// at the window's centre (structure there that floors lack), clamping and the mosaic.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "throng/vision/head_patches.hpp"

namespace tv = throng::vision;

namespace {

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

tv::PatchSetConfig small(uint64_t seed, int pos, int neg) {
  tv::PatchSetConfig c;
  c.seed = seed;
  c.positives = pos;
  c.negatives = neg;
  return c;
}

// |mean of the window's central 8 x 8 - mean of the ring 6-12 px from the window's centre|:
// a head against its shoulders (and the floor beside them).
double centre_contrast(const cv::Mat& p) {
  const int c = tv::kPatchSide / 2;
  const double centre = cv::mean(p(cv::Rect(c - 4, c - 4, 8, 8)))[0];
  cv::Mat ring = cv::Mat::zeros(p.size(), CV_8UC1);
  ring(cv::Rect(c - 12, c - 12, 24, 24)).setTo(1);
  ring(cv::Rect(c - 6, c - 6, 12, 12)).setTo(0);
  return std::abs(centre - cv::mean(p, ring)[0]);
}

}  // namespace

TEST(HeadPatches, CountsSizesAndKinds) {
  const tv::PatchSet s = tv::generate_patches(small(7, 12, 30));
  ASSERT_EQ(s.positives.size(), 12u);
  ASSERT_EQ(s.negatives.size(), 30u);
  ASSERT_EQ(s.negative_kinds.size(), 30u);
  ASSERT_EQ(s.positive_tilt_deg.size(), 12u);
  ASSERT_EQ(s.negative_tilt_deg.size(), 30u);
  for (const auto* v : {&s.positives, &s.negatives}) {
    for (const cv::Mat& p : *v) {
      EXPECT_EQ(p.rows, tv::kPatchSide);
      EXPECT_EQ(p.cols, tv::kPatchSide);
      EXPECT_EQ(p.type(), CV_8UC1);
    }
  }
  EXPECT_EQ(tv::kPatchSide, 40);
  EXPECT_STREQ(tv::negative_kind_name(tv::NegativeKind::Floor), "floor");
  EXPECT_STREQ(tv::negative_kind_name(tv::NegativeKind::BetweenPeople), "between_people");
}

TEST(HeadPatches, DeterministicAndIndependentOfCounts) {
  const tv::PatchSet a = tv::generate_patches(small(11, 10, 18));
  const tv::PatchSet b = tv::generate_patches(small(11, 10, 18));
  for (size_t i = 0; i < a.positives.size(); ++i) EXPECT_TRUE(same(a.positives[i], b.positives[i]));
  for (size_t i = 0; i < a.negatives.size(); ++i) EXPECT_TRUE(same(a.negatives[i], b.negatives[i]));
  // A sample does not depend on how many others are made.
  const tv::PatchSet fewer = tv::generate_patches(small(11, 4, 7));
  for (size_t i = 0; i < fewer.positives.size(); ++i)
    EXPECT_TRUE(same(fewer.positives[i], a.positives[i]));
  for (size_t i = 0; i < fewer.negatives.size(); ++i)
    EXPECT_TRUE(same(fewer.negatives[i], a.negatives[i]));
  EXPECT_TRUE(same(tv::generate_positive(small(11, 0, 0), 9).patch, a.positives[9]));
  EXPECT_TRUE(same(tv::generate_negative(small(11, 0, 0), 17).patch, a.negatives[17]));
  // Another seed, other patches; positives and negatives differ from each other.
  const tv::PatchSet c = tv::generate_patches(small(12, 10, 18));
  int differ = 0;
  for (size_t i = 0; i < a.positives.size(); ++i)
    differ += same(a.positives[i], c.positives[i]) ? 0 : 1;
  for (size_t i = 0; i < a.negatives.size(); ++i)
    differ += same(a.negatives[i], c.negatives[i]) ? 0 : 1;
  EXPECT_EQ(differ, 28);
  // Neighbouring indices are not the same scene.
  EXPECT_FALSE(same(a.positives[0], a.positives[1]));
}

TEST(HeadPatches, EveryKindOfNegativeInSixHundred) {
  const auto t0 = std::chrono::steady_clock::now();
  const tv::PatchSet s = tv::generate_patches(small(3, 0, 600));
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Kinds in turn, the same as one sample made alone (a few: each costs a render).
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(s.negative_kinds[i], static_cast<tv::NegativeKind>(i % tv::kNegativeKinds));
    EXPECT_EQ(tv::generate_negative(small(3, 0, 0), static_cast<int>(i)).kind, s.negative_kinds[i]);
  }
  std::map<tv::NegativeKind, int> counts;
  for (tv::NegativeKind k : s.negative_kinds) ++counts[k];
  ASSERT_EQ(counts.size(), static_cast<size_t>(tv::kNegativeKinds));
  for (const auto& [k, n] : counts) EXPECT_GE(n, 80) << tv::negative_kind_name(k);
  // Not blank: floors have texture and noise, objects and people edges.
  int flat = 0;
  for (const cv::Mat& p : s.negatives) {
    cv::Scalar mean, sd;
    cv::meanStdDev(p, mean, sd);
    if (sd[0] < 1.0) ++flat;
  }
  EXPECT_LT(flat, 30);
  std::printf("600 negatives: %.3f s\n", secs);
}

TEST(HeadPatches, PositivesHaveAHeadAtTheCentre) {
  const tv::PatchSet s = tv::generate_patches(small(5, 150, 150));
  int blank = 0;
  for (const cv::Mat& p : s.positives) {
    cv::Scalar mean, sd;
    cv::meanStdDev(p, mean, sd);
    if (sd[0] < 4) ++blank;
  }
  EXPECT_LT(blank, 8);  // about 5 %
  // A head (hair, a hat, a bald scalp) against shoulders and floor: the window's centre differs
  // from the patch's border more than it does on empty floor.
  double pos = 0, floor = 0;
  int n_floor = 0;
  for (const cv::Mat& p : s.positives) pos += centre_contrast(p);
  pos /= static_cast<double>(s.positives.size());
  for (size_t i = 0; i < s.negatives.size(); ++i) {
    if (s.negative_kinds[i] != tv::NegativeKind::Floor) continue;
    floor += centre_contrast(s.negatives[i]);
    ++n_floor;
  }
  ASSERT_GE(n_floor, 25);
  floor /= n_floor;
  EXPECT_GT(pos, 2 * floor) << "positives " << pos << ", floor " << floor;
  std::printf("centre contrast: positives %.1f, floor negatives %.1f\n", pos, floor);
  // The mean positive is symmetric enough to show a blob at the centre: its centre differs
  // from its border.
  cv::Mat sum = cv::Mat::zeros(tv::kPatchSide, tv::kPatchSide, CV_64FC1);
  for (const cv::Mat& p : s.positives) cv::accumulate(p, sum);
  cv::Mat mean8;
  sum.convertTo(mean8, CV_8U, 1.0 / static_cast<double>(s.positives.size()));
  EXPECT_GT(centre_contrast(mean8), 5);
  if (const char* dir = std::getenv("THRONG_PATCH_MOSAIC")) {
    std::vector<cv::Mat> pos64(s.positives.begin(), s.positives.begin() + 64), neg64;
    for (size_t i = 0; i < 64; ++i) neg64.push_back(s.negatives[i]);
    cv::imwrite(std::string(dir) + "/patches_pos.png", tv::patch_mosaic(pos64, 8));
    cv::imwrite(std::string(dir) + "/patches_neg.png", tv::patch_mosaic(neg64, 8));
    cv::imwrite(std::string(dir) + "/patches_mean.png", mean8);
  }
}

TEST(HeadPatches, TiltSegmentHonoured) {
  tv::PatchSetConfig c = small(9, 60, 60);
  c.min_tilt_deg = 30;
  c.max_tilt_deg = 45;
  const tv::PatchSet s = tv::generate_patches(c);
  double mean = 0;
  for (float t : s.positive_tilt_deg) {
    EXPECT_GE(t, 30 - 0.01);
    EXPECT_LT(t, 45 + 0.01);
    mean += t;
  }
  mean /= static_cast<double>(s.positive_tilt_deg.size());
  EXPECT_NEAR(mean, 37.5, 2.5);
  for (float t : s.negative_tilt_deg) {
    // Negatives' floor points: the segment, give or take what separates a body part's floor
    // point from the person's.
    EXPECT_GE(t, 20);
    EXPECT_LT(t, 55);
  }
  // Near the nadir the segment is small tilts only.
  c.min_tilt_deg = 0;
  c.max_tilt_deg = 10;
  c.negatives = 0;
  for (float t : tv::generate_patches(c).positive_tilt_deg) EXPECT_LT(t, 10.01);
}

TEST(HeadPatches, OutOfRangeConfigIsClamped) {
  tv::PatchSetConfig c;
  c.positives = -5;
  c.negatives = 2;
  c.min_tilt_deg = 70;
  c.max_tilt_deg = 10;  // below min
  c.jitter_px = std::nanf("");
  c.window.window_m = -1;
  const tv::PatchSetConfig k = tv::clamp_patch_config(c);
  EXPECT_EQ(k.positives, 0);
  EXPECT_FLOAT_EQ(k.min_tilt_deg, 70);
  EXPECT_FLOAT_EQ(k.max_tilt_deg, 70.5f);
  EXPECT_FLOAT_EQ(k.jitter_px, 1.5f);
  EXPECT_FLOAT_EQ(k.window.window_m, 0.2f);
  const tv::PatchSet s = tv::generate_patches(c);
  EXPECT_TRUE(s.positives.empty());
  ASSERT_EQ(s.negatives.size(), 2u);
  EXPECT_EQ(s.negatives[0].size(), cv::Size(tv::kPatchSide, tv::kPatchSide));
}

TEST(HeadPatches, Mosaic) {
  EXPECT_TRUE(tv::patch_mosaic({}, 4).empty());
  std::vector<cv::Mat> ps;
  for (int i = 0; i < 5; ++i)
    ps.emplace_back(tv::kPatchSide, tv::kPatchSide, CV_8UC1, cv::Scalar(10 + 40 * i));
  const cv::Mat m = tv::patch_mosaic(ps, 3);
  EXPECT_EQ(m.cols, 3 * 41 - 1);
  EXPECT_EQ(m.rows, 2 * 41 - 1);
  EXPECT_EQ(m.at<uint8_t>(0, 0), 10);
  EXPECT_EQ(m.at<uint8_t>(0, 40), 0);  // the gap
  EXPECT_EQ(m.at<uint8_t>(41 + 5, 41 + 5), 10 + 40 * 4);
  EXPECT_EQ(m.at<uint8_t>(41 + 5, 82 + 5), 0);              // no sixth patch
  EXPECT_EQ(tv::patch_mosaic(ps, 0).cols, tv::kPatchSide);  // one column
}
