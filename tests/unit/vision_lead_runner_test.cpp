// The vision thread: publishes track sets without blocking the reader, keeps retrying a
// missing camera without failing, refuses sources that can never work, stops promptly;
// relearning the background.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "throng/vision/runner.hpp"
#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;
using namespace std::chrono_literals;

namespace {

template <class Pred>
bool wait_until(Pred pred, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return pred();
}

}  // namespace

TEST(VisionRunner, PublishesTracksOfASyntheticCamera) {
  tv::RunnerOptions options;
  options.source = "synthetic:people=6,seed=4,frames=150";
  options.config.codebook.training_frames = 30;
  auto runner = tv::VisionRunner::start(options);
  ASSERT_TRUE(runner) << runner.error().message;
  ASSERT_TRUE(wait_until([&] { return (*runner)->stats().finished; }, 60s));
  const tv::RunnerStats stats = (*runner)->stats();
  EXPECT_EQ(stats.frames, 150u);
  auto latest = (*runner)->latest();
  ASSERT_NE(latest, nullptr);
  EXPECT_EQ(latest->frame_index, 149);
  EXPECT_GE(stats.confirmed_tracks, 2u);
  EXPECT_LT((*runner)->latest_age_s(), 60.0);
}

TEST(VisionRunner, MissingCameraIsRetriedInTheBackground) {
  const auto dir = std::filesystem::temp_directory_path() / "throng_runner_test";
  std::filesystem::create_directories(dir);
  const auto camera = dir / "camera.json";
  std::ofstream(camera) << R"({"image_size": [640, 480],
    "homography": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 1]]})";
  tv::RunnerOptions options;
  options.source = "v4l2:/dev/video93";
  options.camera_file = camera;
  options.retry_min_s = 0.05;
  options.retry_max_s = 0.1;
  auto runner = tv::VisionRunner::start(options);
  ASSERT_TRUE(runner) << runner.error().message;
  ASSERT_TRUE(wait_until([&] { return (*runner)->stats().source_errors >= 3; }, 20s));
  EXPECT_FALSE((*runner)->stats().connected);
  EXPECT_EQ((*runner)->latest(), nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  (*runner)->stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  std::filesystem::remove_all(dir);
}

TEST(VisionRunner, SourcesThatCanNeverWorkAreErrors) {
  tv::RunnerOptions bad;
  bad.source = "nosuchscheme:foo";
  EXPECT_FALSE(tv::VisionRunner::start(bad));
  bad.source = "file:/nonexistent.mp4";
  bad.config.size_model.default_tilt_deg = 95;  // the default camera could never be made
  auto tilt = tv::VisionRunner::start(bad);
  ASSERT_FALSE(tilt);
  EXPECT_NE(tilt.error().message.find("default_tilt_deg"), std::string::npos)
      << tilt.error().message;
  bad.config = {};
  bad.source = "synthetic:people=2";
  bad.camera_file = "/nonexistent/camera.json";
  auto r = tv::VisionRunner::start(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("camera.json"), std::string::npos) << r.error().message;
}

// A camera without a camera file is no longer refused: it starts from the configured default
// camera and learns its size from the footage; a missing one is retried meanwhile.
TEST(VisionRunner, CameraWithoutCameraFileStartsFromTheDefaultCamera) {
  tv::RunnerOptions options;
  options.source = "file:/nonexistent/throng-runner-no-camera-file.mp4";
  options.retry_min_s = 0.02;
  options.retry_max_s = 0.05;
  auto runner = tv::VisionRunner::start(options);
  ASSERT_TRUE(runner) << runner.error().message;
  EXPECT_EQ((*runner)->stats().calibration_source, "default camera");
  ASSERT_TRUE(wait_until([&] { return (*runner)->stats().source_errors >= 1; }, 20s));
  (*runner)->stop();
}

// relearn_background() restarts the model's training at the next frame: the stage reports no
// one again until it has trained, and the runner counts it.
TEST(VisionRunner, RelearnBackgroundRestartsTraining) {
  tv::RunnerOptions options;
  // Paced at 30 fps: the retraining's second outlasts the test's polling by far.
  options.source = "synthetic:people=4,seed=3,width=160,height=120,fps=30,realtime=1";
  options.config.detector = "blobs";
  options.config.codebook.training_frames = 30;
  auto runner = tv::VisionRunner::start(options);
  ASSERT_TRUE(runner) << runner.error().message;
  ASSERT_TRUE(wait_until([&] { return (*runner)->stats().confirmed_tracks > 0; }, 30s));
  EXPECT_EQ((*runner)->stats().relearns, 0u);
  (*runner)->relearn_background();
  ASSERT_TRUE(wait_until([&] { return (*runner)->stats().relearns >= 1; }, 30s));
  // Training again: for its 30 frames nobody is published as tracked.
  EXPECT_EQ((*runner)->stats().confirmed_tracks, 0u);
  const uint64_t at = (*runner)->stats().frames;
  ASSERT_TRUE(wait_until([&] { return (*runner)->stats().frames >= at + 5; }, 30s));
  EXPECT_EQ((*runner)->stats().relearns, 1u) << "one request, one restart";
  (*runner)->stop();
}

TEST(VisionPipeline, RelearnBackgroundForgetsTheModelAndTheTracks) {
  tv::SyntheticSource source(*tv::parse_synthetic_options("people=6,seed=3,width=200,height=150"));
  tv::VisionConfig config;
  config.detector = "blobs";
  config.codebook.training_frames = 10;
  auto pipeline = tv::Pipeline::create(source.calibration(), config, {200, 150});
  ASSERT_TRUE(pipeline) << pipeline.error().message;
  size_t tracks = 0;
  for (int i = 0; i < 40; ++i) {
    auto f = source.next();
    ASSERT_TRUE(f);
    auto set = pipeline->process(*f);
    ASSERT_TRUE(set);
    tracks = std::max(tracks, (*set)->tracks.size());
  }
  EXPECT_FALSE(pipeline->background().stats().training);
  EXPECT_GT(tracks, 0u);
  pipeline->relearn_background();
  EXPECT_TRUE(pipeline->background().stats().training);
  EXPECT_EQ(pipeline->background().stats().frames, 0);
  EXPECT_TRUE(pipeline->tracks().tracks.empty());
  for (int i = 0; i < 5; ++i) {
    auto f = source.next();
    ASSERT_TRUE(f);
    auto set = pipeline->process(*f);
    ASSERT_TRUE(set);
    EXPECT_TRUE((*set)->tracks.empty()) << "nothing is found while the model trains again";
  }
}

// A size model fitted in the background lands while frames go on, and it is the camera's.
TEST(VisionPipeline, SizeModelFittedInTheBackgroundLands) {
  tv::SyntheticSource source(*tv::parse_synthetic_options(
      "people=15,seed=11,width=320,height=240,tilt=30,camera_height=6,fov=70"));
  tv::VisionConfig config;
  config.detector = "blobs";
  config.codebook.training_frames = 30;
  auto calib = tv::default_camera(config.size_model, {320, 240});
  ASSERT_TRUE(calib);
  auto pipeline = tv::Pipeline::create(*calib, config, {320, 240});
  ASSERT_TRUE(pipeline) << pipeline.error().message;
  pipeline->learn_size_model(tv::size_fit_params(config.size_model), true);
  int frames = 0;
  for (; frames < 900 && !pipeline->size_fit(); ++frames) {
    auto f = source.next();
    ASSERT_TRUE(f);
    ASSERT_TRUE(pipeline->process(*f));
  }
  ASSERT_TRUE(pipeline->size_fit()) << pipeline->size_model_status().error().message;
  EXPECT_NEAR(pipeline->size_fit()->tilt_deg, 30, 6);
  EXPECT_NEAR(pipeline->size_fit()->camera_height_m, 6, 1.2);
  // The stage uses it: its calibration is the fit's.
  EXPECT_NEAR(pipeline->calibration().geometry().height_m, pipeline->size_fit()->camera_height_m,
              1e-9);
}
