// throng-eval: runs the vision pipeline over a source and prints detection and tracking scores
// and per-stage timings (docs/vision.md). Exit codes: 0 ok, 2 bad arguments or input, 3 the
// source failed.
#include <cstdio>
#include <iostream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <opencv2/core/utility.hpp>

#include "throng/vision/evaluation.hpp"

namespace tv = throng::vision;

int main(int argc, char** argv) {
  CLI::App app{"Throng vision evaluation: detection/tracking scores and timings"};
  tv::EvalOptions options;
  std::string gt, camera, config_file, detector, model, match = "auto";
  std::string render_dir, video, tracks_out, counts_csv, gt_points, points_out;
  bool json = false, print_config = false;
  int threads = 0;
  app.add_option("--source", options.source, "Source URI (synthetic:..., file:..., images:...)")
      ->required();
  app.add_option("--gt", gt, "Ground truth, MOTChallenge format (synthetic: from the source)");
  app.add_option("--gt-world-scale", options.gt_world_to_metres,
                 "Metres per ground-truth world unit (0.001 for PETS 2009 millimetres)");
  app.add_option("--camera", camera, "Camera file (synthetic: the source's own camera)");
  app.add_option("--config", config_file, "Vision configuration JSON (content/vision/*.json)");
  app.add_option("--frames", options.frames, "Stop after this many frames (default: all)");
  app.add_option("--detector", detector,
                 "Detector: slbp (the S-LBP/SVM head detector, default), cnn (the learned head "
                 "detector) or blobs (foreground regions alone)")
      ->check(CLI::IsMember({"slbp", "cnn", "blobs"}));
  app.add_option("--model", model,
                 "The detector's model (default: content/models/head-slbp.json for slbp, "
                 "content/models/head-cnn.onnx for cnn)");
  app.add_option("--match", match, "Matching: auto, floor (0.3 m) or iou (>= 0.5)")
      ->check(CLI::IsMember({"auto", "floor", "iou"}));
  app.add_option("--max-distance", options.max_floor_distance_m, "Floor match gate, metres");
  app.add_option("--min-iou", options.min_iou, "Image match gate, IoU");
  app.add_option("--score-from", options.score_from,
                 "First scored frame (default: after the background training)");
  app.add_flag("--foreground", options.foreground,
               "Also score foreground masks against the synthetic truth (F-measure, recovery)");
  app.add_flag("--compare", options.compare, "Run OpenCV MOG2 and KNN side by side");
  app.add_option("--threads", threads, "Background model threads (default: the config's)");
  app.add_option("--render", render_dir, "Write annotated frames (PNG) into this folder");
  app.add_option("--video", video, "Write an annotated video (.mp4 or .avi)");
  app.add_option("--tracks-out", tracks_out, "Write confirmed tracks (MOTChallenge lines)");
  app.add_option("--counts", counts_csv, "Write per-frame counts (CSV)");
  app.add_option("--prime", options.prime,
                 "Learn the background from the first N frames (all if shorter), then run and "
                 "score from frame 0")
      ->check(CLI::Range(int64_t{0}, int64_t{30000}));
  app.add_option("--gt-points", gt_points,
                 "Hand-labelled head points, CSV frame,x,y,certain (content/eval/)");
  app.add_option("--point-radius", options.point_radius_fraction,
                 "Head point match radius, fraction of the image width")
      ->check(CLI::Range(0.001, 0.5));
  app.add_option("--points-out", points_out,
                 "Write each frame's confirmed head points, CSV frame,id,x,y");
  app.add_flag("--print-config", print_config, "Print the effective configuration and exit");
  app.add_flag("--json", json, "Print one JSON object");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the message (or --help)
    return code == 0 ? 0 : 2;
  }

  // Log lines (a size model that cannot be fitted, ...) go to stderr: stdout is the report.
  spdlog::set_default_logger(spdlog::stderr_color_mt("throng-eval"));
  spdlog::set_level(spdlog::level::warn);
  if (!config_file.empty()) {
    auto config = tv::load_vision_config(config_file);
    if (!config) {
      std::fprintf(stderr, "throng-eval: %s\n", config.error().message.c_str());
      return 2;
    }
    options.config = std::move(*config);
  }
  if (threads > 0) options.config.threads = threads;
  if (!detector.empty()) options.config.detector = detector;
  if (!model.empty() && options.config.detector == "slbp") options.config.head_model = model;
  if (!model.empty() && options.config.detector == "cnn") options.config.cnn_model = model;
  if (!model.empty() && options.config.detector == "blobs")
    std::fprintf(stderr, "throng-eval: --model is not used with --detector %s\n",
                 options.config.detector.c_str());
  // OpenCV's own parallel loops (MOG2, KNN, morphology, optical flow) get the same number of
  // threads as the codebook, so that the side-by-side timings compare like with like.
  cv::setNumThreads(options.config.threads);
  if (print_config) {
    std::cout << tv::vision_config_json(options.config) << "\n";
    return 0;
  }
  if (!gt.empty()) options.gt = gt;
  if (!camera.empty()) options.camera = camera;
  if (match == "floor") options.match = tv::MatchBy::Floor;
  if (match == "iou") options.match = tv::MatchBy::Iou;
  if (!render_dir.empty()) options.render_dir = render_dir;
  if (!video.empty()) options.video = video;
  if (!tracks_out.empty()) options.tracks_out = tracks_out;
  if (!counts_csv.empty()) options.counts_csv = counts_csv;
  if (!gt_points.empty()) options.gt_points = gt_points;
  if (!points_out.empty()) options.points_out = points_out;

  auto report = tv::evaluate(options);
  if (!report) {
    std::fprintf(stderr, "throng-eval: %s (%s)\n", report.error().message.c_str(),
                 tv::error_code_name(report.error().code));
    const tv::ErrorCode code = report.error().code;
    return code == tv::ErrorCode::BadInput || code == tv::ErrorCode::NotFound ||
                   code == tv::ErrorCode::Unsupported
               ? 2
               : 3;
  }
  std::cout << (json ? tv::report_json(*report, options.foreground)
                     : tv::report_text(*report, options.foreground))
            << "\n";
  return 0;
}
