// The learned head detector: the shipped network against PyTorch's output, its start-up
// errors, its configuration, the scale it runs at and what it finds on synthetic frames.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "throng/vision/head_cnn.hpp"
#include "throng/vision/head_points.hpp"
#include "throng/vision/pipeline.hpp"
#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;
namespace fs = std::filesystem;

namespace {

fs::path models_dir() {
  return fs::path(THRONG_SOURCE_DIR) / "content" / "models";
}

nlohmann::json shipped_report() {
  std::ifstream in(models_dir() / "head-cnn.report.json");
  return nlohmann::json::parse(in);
}

fs::path temp_file(const std::string& name, const std::string& text) {
  const auto path = fs::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

tv::Calibration overhead(double height, cv::Size size, double px_per_m) {
  const double k = 1.0 / px_per_m;
  const cv::Matx33d h(k, 0, -k * 0.5 * (size.width - 1), 0, -k, k * 0.5 * (size.height - 1), 0, 0,
                      1);
  return *tv::Calibration::from_homography(h, size, std::nullopt, {height, {0, 0}});
}

}  // namespace

TEST(HeadCnn, ShippedNetworkGivesPyTorchsOutputOnTheReferenceImage) {
  const nlohmann::json report = shipped_report();
  EXPECT_EQ(report.at("format"), "throng-head-cnn");
  EXPECT_LE(report.at("onnx_bytes").get<int64_t>(), 2 << 20);
  EXPECT_LE(report.at("gmac_640x368").get<double>(), 0.2);
  const nlohmann::json& ref = report.at("reference");
  const cv::Mat image = cv::imread((models_dir() / ref.at("input").get<std::string>()).string());
  ASSERT_FALSE(image.empty());
  auto cnn = tv::HeadCnn::load(tv::default_head_cnn_path(), {});
  ASSERT_TRUE(cnn) << cnn.error().message;
  const cv::Mat out = cnn->forward(tv::head_cnn_input(image));
  const auto shape = ref.at("shape").get<std::vector<int>>();
  ASSERT_EQ(out.dims, 4);
  ASSERT_EQ(shape.size(), 3u);
  ASSERT_EQ(out.size[1], shape[0]);
  ASSERT_EQ(out.size[2], shape[1]);
  ASSERT_EQ(out.size[3], shape[2]);
  const auto expected = ref.at("output").get<std::vector<float>>();
  ASSERT_EQ(expected.size(), out.total());
  const float* got = out.ptr<float>();
  double worst = 0;
  for (size_t k = 0; k < expected.size(); ++k)
    worst = std::max(worst, static_cast<double>(std::abs(got[k] - expected[k])));
  // The reference is rounded to 7 decimals; float convolutions in another order differ by
  // about 1e-6 after 11 layers.
  EXPECT_LT(worst, 2e-5) << "largest difference from PyTorch";
}

TEST(HeadCnn, MissingOrBrokenNetworkIsAnErrorNamingTheFile) {
  const fs::path missing = fs::temp_directory_path() / "throng_no_such_network.onnx";
  auto none = tv::HeadCnn::load(missing, {});
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, tv::ErrorCode::NotFound);
  EXPECT_NE(none.error().message.find(missing.string()), std::string::npos);

  const fs::path junk = temp_file("throng_junk_network.onnx", "not a network at all");
  auto bad = tv::HeadCnn::load(junk, {});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, tv::ErrorCode::BadInput);
  EXPECT_NE(bad.error().message.find(junk.string()), std::string::npos);

  tv::HeadCnnParams params;
  params.threshold = 1.5f;
  auto refused = tv::HeadCnn::load(tv::default_head_cnn_path(), params);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("threshold"), std::string::npos);

  tv::VisionConfig config;
  config.detector = "cnn";
  config.cnn_model = junk;
  auto pipeline = tv::Pipeline::create(overhead(5, {320, 240}, 50), config, {320, 240});
  ASSERT_FALSE(pipeline);
  EXPECT_NE(pipeline.error().message.find(junk.string()), std::string::npos);
}

TEST(HeadCnn, ConfigSectionReadsBackAndRefusesWhatItDoesNotKnow) {
  auto c = tv::parse_vision_config(
      R"({"detector": "cnn", "cnn": {"model": "n.onnx", "threshold": 0.5, "max_scale": 0.75}})",
      "mem");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->detector, "cnn");
  EXPECT_EQ(c->cnn_model, fs::path("n.onnx"));
  EXPECT_FLOAT_EQ(c->cnn.threshold, 0.5f);
  EXPECT_FLOAT_EQ(c->cnn.max_scale, 0.75f);
  auto back = tv::parse_vision_config(tv::vision_config_json(*c), "printed");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_FLOAT_EQ(back->cnn.threshold, 0.5f);

  auto unknown = tv::parse_vision_config(R"({"cnn": {"treshold": 0.5}})", "mem");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("/cnn/treshold"), std::string::npos);
  auto below =
      tv::parse_vision_config(R"({"cnn": {"threshold": 0.6, "background_threshold": 0.5}})", "mem");
  ASSERT_FALSE(below);
  EXPECT_NE(below.error().message.find("background_threshold"), std::string::npos);
  auto other = tv::parse_vision_config(R"({"detector": "yolo"})", "mem");
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("cnn"), std::string::npos);
}

TEST(HeadCnn, ScaleFollowsTheCameraWithinThePixelBudget) {
  auto cnn = tv::HeadCnn::load(tv::default_head_cnn_path(), {});
  ASSERT_TRUE(cnn) << cnn.error().message;
  const cv::Size hd(1280, 720);
  // No camera known: the pixel budget alone, 640 x 368 pixels' worth.
  EXPECT_NEAR(cnn->scale_for(hd, overhead(6, hd, 100), false),
              std::sqrt(640.0 * 368 / (1280 * 720)), 1e-6);
  // A camera with 300 px per metre at head height, whose heads (0.18 m) are 54 px: to 9 px.
  const tv::Calibration close = overhead(6, hd, 300 * (6 - 1.6) / 6);
  EXPECT_NEAR(cnn->scale_for(hd, close, true), 9.0 / 54.0, 0.005);
  // Small heads are never scaled up past max_scale (1), and the budget still holds.
  EXPECT_NEAR(cnn->scale_for({640, 360}, overhead(30, {640, 360}, 10), true), 1.0, 1e-9);
}

TEST(HeadCnn, FindsThePeopleOfSyntheticFramesAndTheForegroundIsOnlyAPrior) {
  tv::SyntheticConfig sc;
  sc.people = 25;
  sc.seed = 5;
  sc.width = 640;
  sc.height = 360;
  sc.camera_height_m = 6;
  sc.fov_deg = 80;
  tv::SyntheticSource source(sc);
  auto cnn = tv::HeadCnn::load(tv::default_head_cnn_path(), {});
  ASSERT_TRUE(cnn) << cnn.error().message;
  // One-to-one, nearest first, within 3 % of the width: how hand-labelled frames are scored.
  tv::PointAccumulator score(0.03 * sc.width);
  for (int k = 0; k < 20; ++k) {
    auto frame = source.next();
    ASSERT_TRUE(frame);
    if (k % 5 != 4) continue;
    std::vector<tv::HeadLabel> truth;
    for (const tv::GroundTruthPerson& p : source.ground_truth()) {
      const cv::Point2f h = p.head_centre;
      if (p.visible && h.x >= 0 && h.y >= 0 && h.x < static_cast<float>(sc.width) &&
          h.y < static_cast<float>(sc.height))
        truth.push_back({h, true});
    }
    const cv::Mat full(frame->image.size(), CV_8UC1, cv::Scalar(255));
    std::vector<cv::Point2f> found;
    for (const tv::Detection& d : cnn->detect(frame->image, full, source.calibration(), true))
      found.push_back(d.image_point);
    score.add_frame(truth, found);
  }
  const tv::PointScore s = score.summary();
  const auto tp = static_cast<double>(s.true_positives);
  const auto truth_total = static_cast<double>(s.true_positives + s.false_negatives);
  const auto found_total = static_cast<double>(s.true_positives + s.false_positives);
  // The shipped network is sure of what it finds on the synthetic camera but misses many of
  // its people (docs/vision.md: here 37 of 65 heads found and 1 false, recall 0.57 and precision
  // 0.97); real footage is what it was chosen on.
  ASSERT_GT(truth_total, 40);
  EXPECT_GE(tp, 0.85 * found_total) << truth_total << " people";
  EXPECT_GE(tp, 0.3 * truth_total) << found_total << " found";

  // Where the background model sees nothing, a head needs background_threshold: at 1 none is
  // sure enough; with the foreground everywhere they are all back.
  tv::HeadCnnParams strict;
  strict.background_threshold = 1.0f;
  auto prior = tv::HeadCnn::load(tv::default_head_cnn_path(), strict);
  ASSERT_TRUE(prior);
  auto frame = source.next();
  ASSERT_TRUE(frame);
  const cv::Mat empty(frame->image.size(), CV_8UC1, cv::Scalar(0));
  const cv::Mat full(frame->image.size(), CV_8UC1, cv::Scalar(255));
  EXPECT_TRUE(prior->detect(frame->image, empty, source.calibration(), true).empty());
  const auto with_fg = prior->detect(frame->image, full, source.calibration(), true);
  EXPECT_EQ(with_fg.size(), cnn->detect(frame->image, full, source.calibration(), true).size());
  EXPECT_GT(with_fg.size(), 3u);
  for (const tv::Detection& d : with_fg) {
    EXPECT_GT(d.score, 0.f);
    EXPECT_LE(d.score, 1.f);
    EXPECT_TRUE(d.box.contains(d.image_point));
  }
}
