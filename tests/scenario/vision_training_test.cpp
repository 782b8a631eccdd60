// The head detector's training pipeline cannot rot: a small model retrained from scratch must
// classify held-out patches well, the same seed must give the same model, and the shipped
// model must still score its figures on patches it never saw (issue "Vision II").
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "throng/vision/head_training.hpp"

namespace tv = throng::vision;

namespace {

// Floors a few points under what was measured (docs/vision.md), precision / recall per
// segment: the small model 0.813 / 0.861 and 0.787 / 0.816 on its held-out patches and footage
// windows; the shipped model 0.834 / 0.887 and 0.775 / 0.827 on generated patches of seeds the
// trainer never uses. Far from the 0.97 (not met, see docs/vision.md); a broken
// pipeline scores near chance (0.25 / 0.5).
constexpr double kSmallMinPrecision = 0.75, kSmallMinRecall = 0.78;
constexpr double kShippedMinPrecision = 0.75, kShippedMinRecall = 0.80;

tv::HeadTrainConfig small_config() {
  tv::HeadTrainConfig c;
  c.seed = 5;
  c.segment_edges_deg = {0, 30, 70};
  c.positives = 400;
  c.initial_negatives = 1200;
  c.pool_negatives = 1200;
  c.rounds = 1;
  c.validation_positives = 150;
  c.validation_negatives = 450;
  c.held_out_positives = 200;
  c.held_out_negatives = 600;
  c.footage_clips = 2;
  c.footage_frames = 8;
  c.footage_negatives_per_frame = 40;
  return c;
}

}  // namespace

TEST(HeadTraining, ASmallModelFromScratchClassifiesHeldOutPatches) {
  tv::HeadTrainReport report;
  auto model = tv::train_head_model(small_config(), &report);
  ASSERT_TRUE(model) << model.error().message;
  ASSERT_EQ(model->segments.size(), 2u);
  ASSERT_EQ(report.segments.size(), 2u);
  for (const auto& s : report.segments) {
    // Mining found hard negatives after L1 (the pool is fresh, L1 is not perfect).
    ASSERT_EQ(s.negatives_per_round.size(), 2u);
    EXPECT_GT(s.negatives_per_round[1], 0);
    EXPECT_GE(s.positives, 800);  // mirrored, plus footage
    std::printf("segment [%g, %g): held-out precision %.3f recall %.3f\n", s.min_tilt_deg,
                s.max_tilt_deg, s.held_out.precision(), s.held_out.recall());
  }
  EXPECT_GE(report.held_out.precision(), kSmallMinPrecision);
  EXPECT_GE(report.held_out.recall(), kSmallMinRecall);
  // The model file round-trips to the same decisions.
  auto back = tv::HeadModel::parse(model->to_json(), "mem");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->to_json(), model->to_json());
}

TEST(HeadTraining, SameSeedSameModelAndBadConfigsAreRefused) {
  tv::HeadTrainConfig c;
  c.seed = 11;
  c.segment_edges_deg = {0, 40};
  c.positives = 60;
  c.initial_negatives = 180;
  c.pool_negatives = 180;
  c.rounds = 1;
  c.validation_positives = c.held_out_positives = 40;
  c.validation_negatives = c.held_out_negatives = 120;
  c.footage_clips = 1;
  c.footage_frames = 3;
  auto a = tv::train_head_model(c, nullptr);
  auto b = tv::train_head_model(c, nullptr);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->to_json(), b->to_json());
  c.seed = 12;
  auto other = tv::train_head_model(c, nullptr);
  ASSERT_TRUE(other);
  EXPECT_NE(other->to_json(), a->to_json());

  c.segment_edges_deg = {30, 10};
  EXPECT_FALSE(tv::train_head_model(c, nullptr));
  c.segment_edges_deg = {0, 40};
  c.positives = 0;
  EXPECT_FALSE(tv::train_head_model(c, nullptr));
}

TEST(HeadTraining, TheShippedModelScoresPatchesItNeverSaw) {
  const auto file = tv::default_head_model_path();
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  auto model = tv::HeadModel::load(file);
  ASSERT_TRUE(model) << model.error().message;
  EXPECT_NE(model->provenance.find("throng-train-detector"), std::string::npos);
  // A seed the trainer never uses for its own sets, per segment's tilt range.
  tv::PatchScore all;
  float lo = 0;
  for (size_t s = 0; s < model->segments.size(); ++s) {
    tv::PatchSetConfig p;
    p.seed = 0xC0FFEE + s;
    p.positives = 300;
    p.negatives = 900;
    p.min_tilt_deg = lo;
    p.max_tilt_deg = std::min(model->segments[s].max_tilt_deg, 70.0f);
    p.window = model->window;
    lo = model->segments[s].max_tilt_deg;
    const tv::PatchSet set = tv::generate_patches(p);
    const tv::PatchScore score =
        tv::score_patches(model->segments[s], model->window, set.positives, set.negatives);
    std::printf("segment %zu: precision %.3f recall %.3f\n", s, score.precision(), score.recall());
    all.tp += score.tp, all.fp += score.fp, all.fn += score.fn, all.tn += score.tn;
  }
  EXPECT_GE(all.precision(), kShippedMinPrecision);
  EXPECT_GE(all.recall(), kShippedMinRecall);
}
