// The head detector's model file, its fast window scoring, the canonical window and the
// pipeline's start-up checks (issue "Vision II").
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "throng/vision/head_detector.hpp"
#include "throng/vision/pipeline.hpp"

namespace tv = throng::vision;

namespace {

tv::HeadModel random_model(uint32_t seed, int segments) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  tv::HeadModel m;
  for (int s = 0; s < segments; ++s) {
    tv::HeadSegment seg;
    seg.max_tilt_deg = s + 1 == segments ? 90.0f : 20.0f * static_cast<float>(s + 1);
    seg.bias = g(rng);
    seg.threshold = 0.25f * g(rng);
    seg.weights.resize(tv::kSlbpDims);
    for (float& w : seg.weights) w = g(rng);
    m.segments.push_back(seg);
  }
  m.provenance = "unit test";
  return m;
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

tv::Calibration overhead(double height, cv::Size size = {640, 480}) {
  // Pinhole looking down from `height` m over (0, 0): 100 px per metre on the floor.
  const double k = 0.01;
  const cv::Matx33d h(k, 0, -k * 319.5, 0, -k, k * 239.5, 0, 0, 1);
  return *tv::Calibration::from_homography(h, size, std::nullopt, {height, {0, 0}});
}

}  // namespace

TEST(HeadModel, RoundTripsThroughJson) {
  const tv::HeadModel m = random_model(3, 3);
  auto back = tv::HeadModel::parse(m.to_json(), "mem");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->segments.size(), 3u);
  EXPECT_EQ(back->provenance, "unit test");
  for (size_t s = 0; s < 3; ++s) {
    EXPECT_FLOAT_EQ(back->segments[s].max_tilt_deg, m.segments[s].max_tilt_deg);
    ASSERT_EQ(back->segments[s].weights.size(), static_cast<size_t>(tv::kSlbpDims));
    for (size_t k = 0; k < m.segments[s].weights.size(); k += 97)
      EXPECT_NEAR(back->segments[s].weights[k], m.segments[s].weights[k],
                  1e-5 * std::abs(m.segments[s].weights[k]) + 1e-9);
  }
  // What the file says is what is read: a second round trip changes nothing.
  EXPECT_EQ(tv::HeadModel::parse(back->to_json(), "mem")->to_json(), back->to_json());
}

TEST(HeadModel, PicksTheSegmentOfTheTilt) {
  const tv::HeadModel m = random_model(1, 3);  // < 20, [20, 40), the rest
  EXPECT_EQ(m.segment_index(0), 0u);
  EXPECT_EQ(m.segment_index(19.9), 0u);
  EXPECT_EQ(m.segment_index(20), 1u);
  EXPECT_EQ(m.segment_index(39), 1u);
  EXPECT_EQ(m.segment_index(75), 2u);
}

TEST(HeadModel, RefusesMissingCorruptAndForeignFiles) {
  auto missing = tv::HeadModel::load("/nonexistent/dir/head-slbp.json");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, tv::ErrorCode::NotFound);
  EXPECT_NE(missing.error().message.find("/nonexistent/dir/head-slbp.json"), std::string::npos);

  const auto corrupt = temp_file("throng_heads_corrupt.json", "{\"format\": \"throng-head-det");
  auto c = tv::HeadModel::load(corrupt);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, tv::ErrorCode::BadInput);
  EXPECT_NE(c.error().message.find(corrupt.string()), std::string::npos);

  const std::string good = random_model(2, 2).to_json();
  auto edit = [&](auto&& f) {
    nlohmann::json j = nlohmann::json::parse(good);
    f(j);
    return tv::HeadModel::parse(j.dump(), "edited.json");
  };
  auto kernel = edit([](nlohmann::json& j) { j["features"]["window"] = 24; });
  ASSERT_FALSE(kernel);
  EXPECT_NE(kernel.error().message.find("trained for features"), std::string::npos);
  EXPECT_NE(kernel.error().message.find("edited.json"), std::string::npos);
  auto layout = edit([](nlohmann::json& j) { j["features"]["grids"] = {1, 2, 4}; });
  EXPECT_FALSE(layout);
  auto version = edit([](nlohmann::json& j) { j["version"] = 2; });
  ASSERT_FALSE(version);
  EXPECT_NE(version.error().message.find("version 2"), std::string::npos);
  auto count = edit([](nlohmann::json& j) { j["segments"][0]["weights"].erase(0); });
  ASSERT_FALSE(count);
  EXPECT_NE(count.error().message.find("1159 weights"), std::string::npos);
  auto order = edit([](nlohmann::json& j) { j["segments"][1]["max_tilt_deg"] = 10; });
  EXPECT_FALSE(order);
  auto format = edit([](nlohmann::json& j) { j["format"] = "something-else"; });
  EXPECT_FALSE(format);
  auto nan = edit([](nlohmann::json& j) { j["segments"][0]["bias"] = "nan"; });
  EXPECT_FALSE(nan);
  EXPECT_TRUE(edit([](nlohmann::json&) {}));
}

TEST(HeadDetector, FastWindowScoreEqualsTheDescriptorsDecision) {
  cv::Mat gray(90, 120, CV_8UC1);
  cv::randu(gray, 0, 255);
  cv::GaussianBlur(gray, gray, {5, 5}, 1.2);  // some structure, not only noise
  cv::Mat codes;
  tv::lbp_codes(gray, codes);
  const tv::SlbpIntegral integral(codes);
  const tv::HeadModel m = random_model(9, 1);
  std::vector<float> desc(tv::kSlbpDims);
  // Cell histograms on lattices of 1, 2 and 4 pixels give the same decisions.
  for (int stride : {1, 2, 4}) {
    tv::SlbpCells cells;
    cells.build(codes, stride);
    for (const cv::Point at : {cv::Point(0, 0), cv::Point(8, 12), cv::Point(88, 56)}) {
      if (at.x % stride || at.y % stride) continue;
      tv::slbp_descriptor(integral, at, desc.data());
      const float slow = tv::HeadModel::decision(m.segments[0], desc.data());
      EXPECT_NEAR(tv::HeadDetector::window_decision(cells, at, m.segments[0]), slow,
                  1e-3f * (1 + std::abs(slow)))
          << at << " stride " << stride;
      // And the descriptor built from the cells is the integral's.
      std::vector<float> from_cells(tv::kSlbpDims);
      tv::HeadDetector::window_descriptor(cells, at, from_cells.data());
      for (size_t k = 0; k < from_cells.size(); k += 37) EXPECT_NEAR(from_cells[k], desc[k], 1e-5f);
    }
  }
}

TEST(HeadWindow, CanonicalTransformScalesAndTurnsThePersonUp) {
  const tv::Calibration calib = overhead(4.0);
  const tv::HeadWindowParams p;
  // A person 2 m to the right of the nadir leans to the right in the image: their vertical
  // axis must point up the canonical frame.
  const cv::Point2f floor(2, 0);
  const cv::Point2f head = calib.floor_to_image(floor, p.body_height_m);
  const cv::Point2f feet = calib.floor_to_image(floor, 0);
  ASSERT_GT(head.x, feet.x);
  const cv::Matx23d a = tv::canonical_transform(calib, floor, head, {20, 20}, p);
  auto apply = [&](cv::Point2f q) {
    return cv::Point2d(a(0, 0) * q.x + a(0, 1) * q.y + a(0, 2),
                       a(1, 0) * q.x + a(1, 1) * q.y + a(1, 2));
  };
  EXPECT_NEAR(apply(head).x, 20, 1e-6);
  EXPECT_NEAR(apply(head).y, 20, 1e-6);
  const cv::Point2d f = apply(feet);
  EXPECT_NEAR(f.x, 20, 1e-6);  // straight below the head
  EXPECT_GT(f.y, 20);
  // Scale: window_m at shoulder height spans the window.
  const double ppm = calib.pixels_per_metre(floor, p.scale_height_m);
  EXPECT_NEAR(ppm, 100 * 4.0 / (4.0 - p.scale_height_m), 0.5);
  EXPECT_NEAR(std::hypot(a(0, 0), a(1, 0)), tv::kSlbpWindow / (p.window_m * ppm), 1e-6);
  // Tilt grows with the distance from the nadir.
  EXPECT_NEAR(tv::view_tilt_deg(calib, {0, 0}, p), 0, 1e-9);
  EXPECT_NEAR(tv::view_tilt_deg(calib, floor, p), std::atan2(2.0, 2.5) * 180 / M_PI, 1e-6);
  // Under the camera the axis is a point: no rotation.
  const cv::Matx23d n = tv::canonical_transform(calib, {0, 0}, {319.5f, 239.5f}, {0, 0}, p);
  EXPECT_NEAR(n(0, 1), 0, 1e-12);
  EXPECT_GT(n(0, 0), 0);
}

TEST(HeadDetector, ValidatesItsParams) {
  tv::HeadDetectorParams p;
  EXPECT_TRUE(tv::validate_head_params(p));
  p.stride_px = 0;
  EXPECT_FALSE(tv::validate_head_params(p));
  p.stride_px = 3;  // not a divisor of the 8-pixel cell
  EXPECT_FALSE(tv::validate_head_params(p));
  p = {};
  p.nms_m = 0;
  EXPECT_FALSE(tv::validate_head_params(p));
  p = {};
  p.min_foreground = 1.5f;
  EXPECT_FALSE(tv::validate_head_params(p));
}

TEST(HeadDetector, FindsNothingOnAnEmptyMaskAndRejectsBadInput) {
  tv::HeadDetector d(random_model(4, 1), {});
  const tv::Calibration calib = overhead(4.5);
  cv::Mat gray(480, 640, CV_8UC1, cv::Scalar(128)), mask(480, 640, CV_8UC1, cv::Scalar(0));
  EXPECT_TRUE(d.detect(gray, mask, calib).empty());
  EXPECT_EQ(d.windows_scored(), 0);
  cv::Mat small(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_TRUE(d.detect(gray, small, calib).empty());
}

TEST(HeadDetector, OneDetectionPerHeadAfterSuppression) {
  // A model that likes every window (huge bias): NMS must leave heads at least nms_m apart,
  // and every detection inside the foreground's neighbourhood.
  tv::HeadModel m = random_model(5, 1);
  for (float& w : m.segments[0].weights) w = 0;
  m.segments[0].bias = 5;
  m.segments[0].threshold = 0;
  tv::HeadDetectorParams params;
  params.snap_m = 0;  // heads alone
  params.cap_by_area = false;
  tv::HeadDetector d(m, params);
  const tv::Calibration calib = overhead(4.5);
  cv::Mat gray(480, 640, CV_8UC1);
  cv::randu(gray, 0, 255);
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(300, 200, 120, 60)).setTo(255);
  const auto dets = d.detect(gray, mask, calib);
  ASSERT_FALSE(dets.empty());
  EXPECT_GT(d.windows_scored(), static_cast<int64_t>(dets.size()));
  for (size_t i = 0; i < dets.size(); ++i) {
    EXPECT_GT(dets[i].score, 0.5f);
    EXPECT_GE(dets[i].image_point.x, 280);
    EXPECT_LE(dets[i].image_point.x, 440);
    for (size_t j = i + 1; j < dets.size(); ++j) {
      const cv::Point2f delta = dets[i].floor - dets[j].floor;
      EXPECT_GE(std::hypot(delta.x, delta.y), params.nms_m - 1e-4);
    }
  }
}

TEST(HeadDetector, SnapsBlobDetectionsToHeadsAndDropsHeadlessRegions) {
  const tv::Calibration calib = overhead(4.5);
  cv::Mat gray(480, 640, CV_8UC1);
  cv::randu(gray, 0, 255);
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  cv::ellipse(mask, {200, 240}, {40, 28}, 0, 0, 360, cv::Scalar(255), cv::FILLED);  // one person
  cv::ellipse(mask, {450, 240}, {40, 28}, 0, 0, 360, cv::Scalar(255), cv::FILLED);  // another
  const auto blobs = tv::find_blobs_in_clean_mask(mask, calib, {});
  ASSERT_EQ(blobs.size(), 2u);
  // Every window a head: each blob detection moves to a head within snap_m, none is added.
  tv::HeadModel likes = random_model(6, 1);
  for (float& w : likes.segments[0].weights) w = 0;
  likes.segments[0].bias = 5;
  likes.segments[0].threshold = 0;
  tv::HeadDetectorParams params;
  tv::HeadDetector d(likes, params);
  const auto dets = d.detect(gray, mask, calib);
  ASSERT_EQ(dets.size(), 2u);
  for (const auto& det : dets) {
    double best = 1e9;
    for (const auto& b : blobs) best = std::min(best, double(cv::norm(det.floor - b.floor)));
    EXPECT_LT(best, params.snap_m + 1e-4);
    EXPECT_GT(det.score, 0.5f);  // a head's score, not a blob stand-in's
  }
  // No window anywhere near a head (decision far below every threshold): both regions dropped.
  tv::HeadModel hates = likes;
  hates.segments[0].bias = -50;
  tv::HeadDetector none(hates, params);
  EXPECT_TRUE(none.detect(gray, mask, calib).empty());
  // Just under the threshold: kept as the blobs' own detections.
  tv::HeadModel almost = likes;
  almost.segments[0].bias = -0.5f;
  almost.segments[0].threshold = 0;
  tv::HeadDetector weak(almost, params);
  const auto kept = weak.detect(gray, mask, calib);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_LT(kept[0].score, 0.5f);
}

TEST(HeadDetector, ABlobInsideAnotherRegionsBoxIsOnePerson) {
  // An L-shaped region whose bounding box holds a second, separate region: the second
  // region's blob belongs to it alone, so nobody is counted twice.
  const tv::Calibration calib = overhead(4.5);
  cv::Mat gray(480, 640, CV_8UC1);
  cv::randu(gray, 0, 255);
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(100, 100, 40, 200)).setTo(255);
  mask(cv::Rect(100, 260, 220, 40)).setTo(255);
  cv::ellipse(mask, {240, 170}, {30, 22}, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  const auto blobs = tv::find_blobs_in_clean_mask(mask, calib, {});
  tv::HeadModel likes = random_model(8, 1);
  for (float& w : likes.segments[0].weights) w = 0;
  likes.segments[0].bias = 5;
  likes.segments[0].threshold = 0;
  tv::HeadDetector d(likes, {});
  const auto dets = d.detect(gray, mask, calib);
  EXPECT_EQ(dets.size(), blobs.size());
}

TEST(VisionConfigHeads, ReadsTheDetectorAndResolvesTheModelNextToTheConfig) {
  const auto dir = std::filesystem::temp_directory_path() / "throng_heads_cfg";
  std::filesystem::create_directories(dir);
  const auto file =
      temp_file("throng_heads_cfg/v.json",
                R"({"detector": "slbp", "heads": {"model": "m.json", "nms_m": 0.4}})");
  auto c = tv::load_vision_config(file);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->detector, "slbp");
  EXPECT_FLOAT_EQ(c->heads.nms_m, 0.4f);
  EXPECT_EQ(c->head_model, dir / "m.json");
  EXPECT_FALSE(tv::parse_vision_config(R"({"detector": "hog"})", "x"));
  EXPECT_FALSE(tv::parse_vision_config(R"({"heads": {"stride_px": 0}})", "x"));
  EXPECT_FALSE(tv::parse_vision_config(R"({"heads": {"modle": "x"}})", "x"));
  EXPECT_FALSE(tv::parse_vision_config(R"({"heads": {"model": 3}})", "x"));
  // Defaults: the head detector with the shipped model.
  EXPECT_EQ(tv::VisionConfig{}.detector, "slbp");
  EXPECT_NE(tv::vision_config_json(tv::VisionConfig{}).find("head-slbp.json"), std::string::npos);
}

TEST(PipelineHeads, AMissingModelIsAStartUpErrorNamingTheFileAndBlobsNeedNone) {
  tv::VisionConfig config;
  config.head_model = "/nonexistent/head-model.json";
  auto p = tv::Pipeline::create(overhead(4.5), config, {640, 480});
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("/nonexistent/head-model.json"), std::string::npos);
  config.detector = "blobs";
  EXPECT_TRUE(tv::Pipeline::create(overhead(4.5), config, {640, 480}));
}
