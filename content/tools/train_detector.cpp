// throng-train-detector: makes the head-and-shoulders detector's model (content/models/
// head-slbp.json) from generated patches, reproducibly from a seed (head_training.hpp). Prints
// the held-out precision and recall per perspective segment; `--report` writes them as JSON.
// Exit codes: 0 done, 2 bad arguments, 3 training or writing failed.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "throng/vision/head_training.hpp"

namespace tv = throng::vision;

namespace {

nlohmann::json score_json(const tv::PatchScore& s) {
  return {{"precision", s.precision()},
          {"recall", s.recall()},
          {"f1", s.f1()},
          {"tp", s.tp},
          {"fp", s.fp},
          {"fn", s.fn},
          {"tn", s.tn}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Throng: train the S-LBP/SVM head-and-shoulders detector on generated patches"};
  tv::HeadTrainConfig config;
  std::string out = "content/models/head-slbp.json", report_file, mosaic_dir;
  app.add_option("--seed", config.seed, "Generator seed (same seed, same model)");
  app.add_option("--out", out, "Model file to write");
  app.add_option("--segments", config.segment_edges_deg,
                 "Perspective segment edges, degrees of view tilt (default 0,30,70)")
      ->delimiter(',');
  app.add_option("--positives", config.positives, "Positives per segment (before mirroring)");
  app.add_option("--negatives", config.initial_negatives, "Initial negatives N1 per segment");
  app.add_option("--pool", config.pool_negatives, "Fresh negatives per mining round");
  app.add_option("--max-hard", config.max_hard_per_round, "Hard negatives kept per round");
  app.add_option("--rounds", config.rounds, "Hard-negative mining rounds after L1");
  app.add_option("--validation-positives", config.validation_positives);
  app.add_option("--validation-negatives", config.validation_negatives);
  app.add_option("--held-out-positives", config.held_out_positives);
  app.add_option("--held-out-negatives", config.held_out_negatives);
  app.add_option("--c", config.c, "SVM soft-margin C");
  app.add_option("--window-m", config.window.window_m, "Window side at shoulder height, metres");
  app.add_option("--smooth", config.window.smooth_sigma_px,
                 "Gaussian sigma (canonical px) on the canonical image before LBP (0: none)");
  app.add_option("--footage-clips", config.footage_clips,
                 "Synthetic-camera clips mined per set (0: generated patches only)");
  app.add_option("--footage-frames", config.footage_frames, "Frames used per clip");
  app.add_option("--footage-negatives", config.footage_negatives_per_frame,
                 "Negative windows per footage frame");
  app.add_flag("--hik,!--no-hik", config.hik, "Second cascade stage (HIK SVM) where it pays off");
  app.add_option("--hik-c", config.hik_c, "HIK SVM soft-margin C");
  app.add_option("--hik-positives", config.hik_max_positives);
  app.add_option("--hik-negatives", config.hik_max_negatives);
  app.add_option("--report", report_file, "Write the training figures as JSON");
  app.add_option("--mosaic", mosaic_dir, "Write mosaics of the first segment's patches (PNG)");
  bool quiet = false;
  app.add_flag("--quiet", quiet, "Only errors");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  spdlog::set_level(quiet ? spdlog::level::err : spdlog::level::info);
  cv::setNumThreads(1);  // the model must not depend on the machine

  if (!mosaic_dir.empty()) {
    tv::PatchSetConfig p;
    p.seed = config.seed;
    p.positives = 64;
    p.negatives = 64;
    p.min_tilt_deg = config.segment_edges_deg.front();
    p.max_tilt_deg = config.segment_edges_deg.size() > 1 ? config.segment_edges_deg[1] : 90;
    p.window = config.window;
    const tv::PatchSet set = tv::generate_patches(p);
    cv::imwrite(mosaic_dir + "/positives.png", tv::patch_mosaic(set.positives, 8));
    cv::imwrite(mosaic_dir + "/negatives.png", tv::patch_mosaic(set.negatives, 8));
  }

  std::ostringstream command;
  command << "throng-train-detector";
  for (int i = 1; i < argc; ++i) command << ' ' << argv[i];
  tv::HeadTrainReport report;
  auto model = tv::train_head_model(config, &report);
  if (!model) {
    std::fprintf(stderr, "throng-train-detector: %s\n", model.error().message.c_str());
    return model.error().code == tv::ErrorCode::BadInput ? 2 : 3;
  }
  model->provenance = fmt::format("{} (held-out precision {:.4f}, recall {:.4f})", command.str(),
                                  report.held_out.precision(), report.held_out.recall());
  if (tv::Status ok = model->save(out); !ok) {
    std::fprintf(stderr, "throng-train-detector: %s\n", ok.error().message.c_str());
    return 3;
  }

  nlohmann::json j;
  j["model"] = out;
  j["seed"] = config.seed;
  j["held_out"] = score_json(report.held_out);
  for (const tv::SegmentTrainReport& s : report.segments) {
    nlohmann::json js{{"min_tilt_deg", s.min_tilt_deg},
                      {"max_tilt_deg", s.max_tilt_deg},
                      {"positives", s.positives},
                      {"negatives_per_round", s.negatives_per_round},
                      {"threshold", s.threshold},
                      {"hik", s.hik},
                      {"hik_support_vectors", s.hik_support_vectors},
                      {"validation_linear", score_json(s.validation_linear)},
                      {"validation", score_json(s.validation)},
                      {"held_out", score_json(s.held_out)},
                      {"seconds", s.seconds}};
    for (const auto& [kind, score] : s.held_out_by_kind)
      js["held_out_false_positive_rate"][kind] =
          score.fp + score.tn > 0 ? double(score.fp) / (score.fp + score.tn) : 0.0;
    j["segments"].push_back(std::move(js));
  }
  if (!report_file.empty()) {
    std::ofstream r(report_file);
    r << j.dump(2) << "\n";
    r.close();
    if (!r) {
      std::fprintf(stderr, "throng-train-detector: cannot write %s\n", report_file.c_str());
      return 3;
    }
  }
  std::cout << fmt::format("{}: held-out precision {:.4f}, recall {:.4f} ({} segments)\n", out,
                           report.held_out.precision(), report.held_out.recall(),
                           report.segments.size());
  return 0;
}
