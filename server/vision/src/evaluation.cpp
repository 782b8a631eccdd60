#include "throng/vision/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>
#include <opencv2/videoio.hpp>

#include "throng/vision/mot_io.hpp"
#include "throng/vision/runner.hpp"
#include "throng/vision/sources.hpp"
#include "throng/vision/synthetic.hpp"

namespace throng::vision {

namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

struct PixelCounts {
  int64_t tp = 0, fp = 0, fn = 0;
  void add(const PixelCounts& o) {
    tp += o.tp;
    fp += o.fp;
    fn += o.fn;
  }
  [[nodiscard]] double precision() const {
    return tp + fp > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fp) : 1.0;
  }
  [[nodiscard]] double recall() const {
    return tp + fn > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fn) : 1.0;
  }
  [[nodiscard]] double f() const {
    if (tp + fp + fn == 0) return 1.0;  // nothing to find and nothing reported
    return 2.0 * static_cast<double>(tp) / static_cast<double>(2 * tp + fp + fn);
  }
};

PixelCounts count_pixels(const cv::Mat& predicted, const cv::Mat& truth) {
  PixelCounts c;
  for (int y = 0; y < truth.rows; ++y) {
    const uint8_t* p = predicted.ptr<uint8_t>(y);
    const uint8_t* t = truth.ptr<uint8_t>(y);
    for (int x = 0; x < truth.cols; ++x) {
      const bool fg = p[x] > 200;  // MOG2/KNN mark shadows 127: background here
      const bool person = t[x] != 0;
      c.tp += fg && person;
      c.fp += fg && !person;
      c.fn += !fg && person;
    }
  }
  return c;
}

// One background model with the detector (heads or blobs) and tracker behind it.
struct Variant {
  std::string name;
  std::optional<Pipeline> pipeline;          // codebook: the real pipeline
  cv::Ptr<cv::BackgroundSubtractor> opencv;  // mog2 / knn
  std::optional<Tracker> tracker;            // for the OpenCV models
  std::optional<HeadDetector> heads;         // for the OpenCV models, with detector "slbp"
  cv::Mat gray;
  cv::Mat fg;
  std::vector<Detection> detections;
  const TrackSet* tracks = nullptr;
  MotAccumulator tracking;
  MotAccumulator detection;
  std::vector<double> total_ms, bg_ms, blobs_ms, heads_ms, tracking_ms;
  PixelCounts fg_outside, fg_all;
  std::vector<double> fg_per_frame;  // F of each scored frame, for recovery
  std::vector<int64_t> fg_frame_index;

  // Detections have no identity across frames: their accumulator matches each frame afresh.
  Variant(std::string n, MatchParams match)
      : name(std::move(n)), tracking(match), detection(without_kept(match)) {}
  static MatchParams without_kept(MatchParams m) {
    m.keep_correspondences = false;
    return m;
  }
};

Status run_variant(Variant& v, const Frame& frame, const Calibration& calib,
                   const VisionConfig& config) {
  if (v.pipeline) {
    auto processed = v.pipeline->process(frame);
    if (!processed) return processed.error();
    v.tracks = *processed;
    v.fg = v.pipeline->foreground();
    v.detections = v.pipeline->detections();
    const StageTimes& t = v.pipeline->times();
    v.total_ms.push_back(t.total);
    v.bg_ms.push_back(t.background);
    v.blobs_ms.push_back(t.blobs);
    v.heads_ms.push_back(t.heads);
    v.tracking_ms.push_back(t.tracking);
    return Ok{};
  }
  const Clock::time_point t0 = Clock::now();
  v.opencv->apply(frame.image, v.fg);
  const Clock::time_point t1 = Clock::now();
  cv::Mat binary;
  cv::threshold(v.fg, binary, 200, 255, cv::THRESH_BINARY);  // shadows (127) out
  clean_foreground(binary, config.blobs, v.fg);              // the same clean-up as the pipeline's
  const Clock::time_point t_heads = Clock::now();
  v.detections =
      find_people(frame.image, v.fg, calib, config.blobs, v.heads ? &*v.heads : nullptr, v.gray);
  v.heads_ms.push_back(v.heads ? ms_between(t_heads, Clock::now()) : 0.0);
  if (config.tracker.appearance_weight_m > 0) {
    cv::Mat hsv;
    for (Detection& d : v.detections) describe_appearance(frame.image, v.fg, d, hsv);
  }
  const Clock::time_point t2 = Clock::now();
  v.tracks = &v.tracker->update(frame, v.detections);
  const Clock::time_point t3 = Clock::now();
  v.total_ms.push_back(ms_between(t0, t3));
  v.bg_ms.push_back(ms_between(t0, t1));
  v.blobs_ms.push_back(ms_between(t1, t2));
  v.tracking_ms.push_back(ms_between(t2, t3));
  return Ok{};
}

std::vector<EvalObject> confirmed(const TrackSet& set) {
  std::vector<EvalObject> out;
  for (const Track& t : set.tracks) {
    if (t.state != TrackState::Confirmed) continue;
    out.push_back(EvalObject{t.id, t.box, t.floor});
  }
  return out;
}

std::vector<EvalObject> as_objects(const std::vector<Detection>& detections) {
  std::vector<EvalObject> out;
  uint32_t id = 1;
  for (const Detection& d : detections) out.push_back(EvalObject{id++, d.box, d.floor});
  return out;
}

// Removes hypotheses that fall on a "don't care" person (mostly outside the image).
void drop_ignored(std::vector<EvalObject>& hyps, const std::vector<EvalObject>& ignored,
                  const MatchParams& match) {
  if (ignored.empty()) return;
  std::erase_if(hyps, [&](const EvalObject& h) {
    return std::any_of(ignored.begin(), ignored.end(), [&](const EvalObject& g) {
      if (match.by == MatchBy::Floor)
        return std::hypot(g.floor.x - h.floor.x, g.floor.y - h.floor.y) <=
               match.max_floor_distance_m;
      return iou(g.box, h.box) >= match.min_iou;
    });
  });
}

cv::Mat annotate(const Frame& frame, const Variant& v, const std::vector<EvalObject>& gt,
                 const std::vector<HeadLabel>* labels) {
  cv::Mat out = frame.image.clone();
  if (!v.fg.empty()) {
    cv::Mat tint(out.size(), CV_8UC3, cv::Scalar(255, 0, 255));
    cv::Mat blended;
    cv::addWeighted(out, 0.6, tint, 0.4, 0, blended);
    blended.copyTo(out, v.fg > 200);
  }
  for (const EvalObject& g : gt) cv::rectangle(out, cv::Rect(g.box), cv::Scalar(255, 160, 0), 1);
  for (const Detection& d : v.detections)
    cv::rectangle(out, cv::Rect(d.box), cv::Scalar(0, 220, 255), 1);
  if (labels) {  // hand labels: cyan certain, yellow doubtful
    for (const HeadLabel& l : *labels) {
      const cv::Scalar colour = l.certain ? cv::Scalar(255, 255, 0) : cv::Scalar(0, 255, 255);
      cv::drawMarker(out, l.point, colour, cv::MARKER_TILTED_CROSS, 9, 1, cv::LINE_AA);
    }
  }
  int confirmed_count = 0;
  if (v.tracks) {
    for (const Track& t : v.tracks->tracks) {
      if (t.state == TrackState::Tentative) continue;
      const bool ok = t.state == TrackState::Confirmed;
      confirmed_count += ok;
      const cv::Scalar colour = ok ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
      cv::rectangle(out, cv::Rect(t.box), colour, 2);
      cv::circle(out, t.image_point, 3, colour, cv::FILLED);
      cv::putText(out, std::to_string(t.id), t.box.tl() + cv::Point2f(2, 14),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
    }
  }
  const std::string label =
      fmt::format("frame {}  detections {}  tracks {}{}", frame.index, v.detections.size(),
                  confirmed_count, gt.empty() ? "" : fmt::format("  truth {}", gt.size()));
  cv::putText(out, label, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 3,
              cv::LINE_AA);
  cv::putText(out, label, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  return out;
}

ForegroundScore finish_fg(const Variant& v, const std::vector<int64_t>& events,
                          const EvalOptions& options) {
  ForegroundScore s;
  s.scored = !v.fg_per_frame.empty();
  s.precision = v.fg_outside.precision();
  s.recall = v.fg_outside.recall();
  s.fmeasure = v.fg_outside.f();
  s.fmeasure_all = v.fg_all.f();
  for (int64_t e : events) {
    // First frame k >= 0 after the event from which recovery_run frames in a row score F >= the
    // target; frames are in stream order with no gaps.
    const auto first = std::lower_bound(v.fg_frame_index.begin(), v.fg_frame_index.end(), e);
    if (first == v.fg_frame_index.end()) continue;
    const size_t start = static_cast<size_t>(first - v.fg_frame_index.begin());
    int found = -1;
    for (size_t i = start; i + static_cast<size_t>(options.recovery_run) <= v.fg_per_frame.size();
         ++i) {
      bool good = true;
      for (int r = 0; r < options.recovery_run && good; ++r)
        good = v.fg_per_frame[i + static_cast<size_t>(r)] >= options.recovery_f;
      if (good) {
        found = static_cast<int>(v.fg_frame_index[i] - e);
        break;
      }
    }
    s.recovery_per_event.push_back(found);
  }
  for (int r : s.recovery_per_event) {
    if (r < 0) {
      s.recovery_frames = -1;
      break;
    }
    s.recovery_frames = std::max(s.recovery_frames, r);
  }
  return s;
}

// Up to `count` frames of the source, skipping frames it could not deliver.
Status read_frames(FrameSource& source, int64_t count, std::vector<Frame>& out) {
  int consecutive_errors = 0;
  while (static_cast<int64_t>(out.size()) < count) {
    Result<Frame> frame = source.next();
    if (!frame) {
      if (frame.error().code == ErrorCode::EndOfStream) break;
      if (++consecutive_errors > 50) {
        return Error{frame.error().code,
                     fmt::format("source keeps failing: {}", frame.error().message)};
      }
      continue;
    }
    consecutive_errors = 0;
    frame->image = frame->image.clone();  // a source may reuse its buffer
    out.push_back(std::move(*frame));
  }
  return Ok{};
}

}  // namespace

Result<EvalReport> evaluate(const EvalOptions& options) {
  auto opened = open_source(options.source);
  if (!opened) return opened.error();
  std::unique_ptr<FrameSource> source = std::move(*opened);
  auto* synthetic = dynamic_cast<SyntheticSource*>(unwrap_source(*source));

  Calibration calibration;
  if (options.camera || synthetic) {
    auto calib = calibration_for(*source, options.camera);
    if (!calib) return calib.error();
    calibration = std::move(*calib);
  } else {
    // No camera file: the configured default camera until the size model is learnt; only
    // image (IoU) matching makes sense then.
    auto calib = default_camera(options.config.size_model,
                                cv::Size(source->info().width, source->info().height));
    if (!calib) return calib.error();
    calibration = std::move(*calib);
  }

  MotFrames gt_frames;
  if (options.gt) {
    auto read = read_mot_file(*options.gt, options.gt_world_to_metres);
    if (!read) return read.error();
    gt_frames = std::move(*read);
  }
  if (options.gt && synthetic) {
    return Error{ErrorCode::BadInput,
                 "--gt with a synthetic: source: the synthetic camera is its own ground truth"};
  }
  if (options.foreground && !synthetic) {
    return Error{ErrorCode::BadInput,
                 "--foreground needs a synthetic: source (it scores against its true masks)"};
  }

  EvalReport report;
  report.detector = options.config.detector;
  report.source = source->info().uri;
  report.has_ground_truth = synthetic != nullptr || options.gt.has_value();
  report.match = options.match.value_or(synthetic || (options.gt && options.camera) ? MatchBy::Floor
                                                                                    : MatchBy::Iou);
  const MatchParams match{report.match, options.max_floor_distance_m, options.min_iou};
  report.scored_from =
      options.score_from >= 0 ? options.score_from : options.config.codebook.training_frames;
  if (synthetic) {
    for (int64_t e : synthetic->illumination_event_frames())
      if (options.frames < 0 || e < options.frames) report.illumination_events.push_back(e);
  }
  const double fps = source->info().fps > 0 ? source->info().fps : 30.0;

  const cv::Size size(source->info().width, source->info().height);
  HeadLabels labels;
  if (options.gt_points) {
    auto read = read_head_labels(*options.gt_points);
    if (!read) return read.error();
    labels = std::move(*read);
    if (Status ok = check_head_labels(labels, *options.gt_points, INT64_MAX, size); !ok)
      return ok.error();
  }
  PointAccumulator points(options.point_radius_fraction * size.width);

  // Priming: the first frames, read once for the background model before the run.
  std::vector<Frame> primer;
  VisionConfig config = options.config;
  if (options.prime > 0) {
    auto again = open_source(options.source);
    if (!again) return again.error();
    if (Status ok = read_frames(**again, options.prime, primer); !ok) return ok.error();
    if (primer.empty()) return Error{ErrorCode::BadInput, "--prime: the source gave no frame"};
    config.codebook.training_frames = static_cast<int>(primer.size());
    config.codebook.training_max_gap = 0;  // half the training, as for any length
    report.primed_frames = static_cast<int64_t>(primer.size());
    report.scored_from = options.score_from >= 0 ? options.score_from : 0;
  }

  std::vector<Variant> variants;
  {
    auto pipeline = Pipeline::create(calibration, config, size);
    if (!pipeline) return pipeline.error();
    variants.emplace_back("codebook", match);
    variants.back().pipeline.emplace(std::move(*pipeline));
    Pipeline& pipeline_ref = *variants.back().pipeline;
    const bool learn_size = !options.camera && !synthetic;
    if (learn_size) pipeline_ref.learn_size_model(size_fit_params(config.size_model));
    for (const Frame& f : primer) {
      if (Status ok = pipeline_ref.learn_background(f); !ok) return ok.error();
    }
    // The camera ran before the clip: the primer once more through the whole stage (the size
    // model learns its people), then the tracks are forgotten and the clip starts.
    if (learn_size) {
      for (const Frame& f : primer) {
        if (auto ok = pipeline_ref.process(f); !ok) return ok.error();
      }
      pipeline_ref.reset_tracks();
    }
    primer.clear();
  }
  if (options.compare) {
    variants.emplace_back("mog2", match);
    variants.back().opencv = cv::createBackgroundSubtractorMOG2();
    variants.back().tracker.emplace(options.config.tracker, calibration);
    variants.emplace_back("knn", match);
    variants.back().opencv = cv::createBackgroundSubtractorKNN();
    variants.back().tracker.emplace(options.config.tracker, calibration);
    if (const auto& main_heads = variants.front().pipeline->head_detector()) {
      variants[1].heads.emplace(main_heads->model(), main_heads->params(), options.config.blobs);
      variants[2].heads.emplace(main_heads->model(), main_heads->params(), options.config.blobs);
    }
  }

  std::ofstream tracks_out, counts_out, points_out;
  if (options.points_out) {
    points_out.open(*options.points_out);
    if (!points_out)
      return Error{ErrorCode::Io, fmt::format("cannot write {}", options.points_out->string())};
    points_out << "frame,id,x,y\n";
  }
  if (options.tracks_out) {
    tracks_out.open(*options.tracks_out);
    if (!tracks_out)
      return Error{ErrorCode::Io, fmt::format("cannot write {}", options.tracks_out->string())};
  }
  if (options.counts_csv) {
    counts_out.open(*options.counts_csv);
    if (!counts_out)
      return Error{ErrorCode::Io, fmt::format("cannot write {}", options.counts_csv->string())};
    counts_out << "frame,detections,tracks,ground_truth\n";
  }
  if (options.render_dir) {
    std::error_code ec;
    std::filesystem::create_directories(*options.render_dir, ec);
    if (ec) {
      return Error{ErrorCode::Io,
                   fmt::format("cannot create {}: {}", options.render_dir->string(), ec.message())};
    }
  }
  cv::VideoWriter video;

  std::vector<double> capture_ms;
  int consecutive_errors = 0;
  bool whole_source = false;
  while (options.frames < 0 || report.frames < options.frames) {
    const Clock::time_point t0 = Clock::now();
    Result<Frame> frame = source->next();
    if (!frame) {
      if (frame.error().code == ErrorCode::EndOfStream) {
        whole_source = true;
        break;
      }
      if (++consecutive_errors > 50) {
        return Error{frame.error().code,
                     fmt::format("source keeps failing: {}", frame.error().message)};
      }
      continue;
    }
    consecutive_errors = 0;
    capture_ms.push_back(ms_between(t0, Clock::now()));
    report.frames += 1;

    std::vector<EvalObject> gt, ignored;
    if (synthetic) {
      for (const GroundTruthPerson& p : synthetic->ground_truth()) {
        if (!p.visible) continue;
        (p.visibility >= options.min_visibility ? gt : ignored)
            .push_back(EvalObject{p.id, p.box, p.floor});
      }
    } else if (auto it = gt_frames.find(frame->index); it != gt_frames.end()) {
      gt = it->second;
    }
    const bool scored = frame->index >= report.scored_from && report.has_ground_truth;

    for (Variant& v : variants) {
      if (Status ok = run_variant(v, *frame, calibration, options.config); !ok) {
        return Error{ok.error().code,
                     fmt::format("frame {}: {}", frame->index, ok.error().message)};
      }
      if (scored) {
        std::vector<EvalObject> hyps = confirmed(*v.tracks);
        std::vector<EvalObject> dets = as_objects(v.detections);
        drop_ignored(hyps, ignored, match);
        drop_ignored(dets, ignored, match);
        v.tracking.add_frame(gt, hyps);
        v.detection.add_frame(gt, dets);
      }
      if (synthetic && options.foreground && frame->index >= report.scored_from) {
        const PixelCounts c = count_pixels(v.fg, synthetic->true_mask());
        v.fg_all.add(c);
        const bool in_window = std::any_of(
            report.illumination_events.begin(), report.illumination_events.end(),
            [&](int64_t e) { return frame->index >= e && frame->index < e + std::lround(fps); });
        if (!in_window) v.fg_outside.add(c);
        v.fg_per_frame.push_back(c.f());
        v.fg_frame_index.push_back(frame->index);
      }
    }

    Variant& main = variants.front();
    const auto labelled = labels.find(frame->index);
    const std::vector<HeadLabel>* frame_labels =
        labelled != labels.end() ? &labelled->second : nullptr;
    if (frame_labels) points.add_frame(*frame_labels, confirmed_head_points(*main.tracks));
    if (points_out) write_head_points(points_out, *main.tracks);
    if (tracks_out) write_mot_tracks(tracks_out, *main.tracks);
    if (counts_out) {
      counts_out << fmt::format("{},{},{},{}\n", frame->index, main.detections.size(),
                                confirmed(*main.tracks).size(), gt.size());
    }
    if (options.render_dir || options.video) {
      const cv::Mat annotated = annotate(*frame, main, gt, frame_labels);
      if (options.render_dir) {
        cv::imwrite((*options.render_dir / fmt::format("frame_{:06d}.png", frame->index)).string(),
                    annotated);
      }
      if (options.video) {
        if (!video.isOpened()) {
          const bool avi = options.video->extension() == ".avi";
          video.open(options.video->string(),
                     avi ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                         : cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                     fps, annotated.size());
          if (!video.isOpened()) {
            return Error{ErrorCode::Io,
                         fmt::format("cannot write video {}", options.video->string())};
          }
        }
        video.write(annotated);
      }
    }
  }

  if (options.gt_points) {
    if (whole_source) {
      if (Status ok = check_head_labels(labels, *options.gt_points, report.frames, size); !ok)
        return ok.error();
    }
    report.points = points.summary();
  }
  if (const auto& fit = variants.front().pipeline->size_fit()) report.size_fit = *fit;
  if (Status why = variants.front().pipeline->size_model_status(); !why) {
    spdlog::warn("vision: no size model from {}: {}; the configured default camera was used",
                 report.source, why.error().message);
  }
  report.capture_ms_median = percentile(capture_ms, 0.5);
  for (size_t i = 0; i < variants.size(); ++i) {
    Variant& v = variants[i];
    VariantResult r;
    r.name = v.name;
    r.tracking = v.tracking.summary();
    r.detection = v.detection.summary();
    r.ms_median = percentile(v.total_ms, 0.5);
    r.ms_p99 = percentile(v.total_ms, 0.99);
    r.stage_median_ms["capture"] = report.capture_ms_median;
    r.stage_median_ms["background"] = percentile(v.bg_ms, 0.5);
    r.stage_median_ms["blobs"] = percentile(v.blobs_ms, 0.5);
    if (options.config.detector != "blobs")
      r.stage_median_ms["heads"] = percentile(v.heads_ms, 0.5);
    r.stage_median_ms["tracking"] = percentile(v.tracking_ms, 0.5);
    r.stage_median_ms["total"] = r.ms_median;
    if (options.foreground) r.fg = finish_fg(v, report.illumination_events, options);
    if (i == 0)
      report.main = std::move(r);
    else
      report.comparison.push_back(std::move(r));
  }
  return report;
}

namespace {

nlohmann::json variant_json(const VariantResult& r, bool foreground) {
  nlohmann::json j;
  j["name"] = r.name;
  j["precision"] = r.detection.precision;
  j["recall"] = r.detection.recall;
  j["f1"] = r.detection.f1;
  j["mota"] = r.tracking.mota;
  j["motp"] = r.tracking.motp;
  j["idf1"] = r.tracking.idf1;
  j["id_switches"] = r.tracking.id_switches;
  j["ms_per_frame_median"] = r.ms_median;
  j["ms_per_frame_p99"] = r.ms_p99;
  j["stages"] = r.stage_median_ms;
  if (foreground) {  // the keys are there even when nothing was scored (fg_fmeasure 0, -1)
    j["fg_scored"] = r.fg.scored;
    j["fg_fmeasure"] = r.fg.fmeasure;
    j["fg_precision"] = r.fg.precision;
    j["fg_recall"] = r.fg.recall;
    j["fg_fmeasure_all"] = r.fg.fmeasure_all;
    j["fg_recovery_frames"] = r.fg.recovery_frames;
    j["fg_recovery_frames_per_event"] = r.fg.recovery_per_event;
  }
  return j;
}

}  // namespace

std::string report_json(const EvalReport& report, bool foreground) {
  nlohmann::json j = variant_json(report.main, foreground);
  j.erase("name");
  j["detector"] = report.detector;
  j["background"] = report.main.name;
  j["source"] = report.source;
  j["frames"] = report.frames;
  j["scored_from"] = report.scored_from;
  j["has_ground_truth"] = report.has_ground_truth;
  j["match"] = report.match == MatchBy::Floor ? "floor" : "iou";
  j["motp_unit"] = report.match == MatchBy::Floor ? "metres" : "iou";
  const MotSummary& t = report.main.tracking;
  j["ground_truth_objects"] = t.ground_truth;
  j["false_positives"] = t.false_positives;
  j["false_negatives"] = t.false_negatives;
  j["fragmentations"] = t.fragmentations;
  j["mostly_tracked"] = t.mostly_tracked;
  j["mostly_lost"] = t.mostly_lost;
  j["gt_trajectories"] = t.gt_trajectories;
  j["idp"] = t.idp;
  j["idr"] = t.idr;
  j["illumination_events"] = report.illumination_events;
  j["primed_frames"] = report.primed_frames;
  if (report.size_fit) {
    const SizeFit& f = *report.size_fit;
    j["size_model"] = {{"camera_height_m", f.camera_height_m},
                       {"tilt_deg", f.tilt_deg},
                       {"focal_px", f.focal_px},
                       {"nadir_px", {f.nadir_px.x, f.nadir_px.y}},
                       {"observations", f.observations},
                       {"inlier_share", f.inlier_share},
                       {"median_error", f.median_error}};
  }
  if (report.points) {
    const PointScore& p = *report.points;
    j["point_precision"] = p.precision;
    j["point_recall"] = p.recall;
    j["point_f1"] = p.f1;
    j["count_mae"] = p.count_mae;
    j["labelled_frames"] = p.labelled_frames;
    j["mean_certain_labels"] = p.mean_certain;
    j["point_error_px"] = p.match_error_px;
  }
  if (!report.comparison.empty()) {
    nlohmann::json all = nlohmann::json::array();
    all.push_back(variant_json(report.main, foreground));
    for (const VariantResult& r : report.comparison) all.push_back(variant_json(r, foreground));
    j["comparison"] = all;
  }
  return j.dump(2);
}

std::string report_text(const EvalReport& report, bool foreground) {
  std::string out = fmt::format("source {}\nframes {} (scored from {}), matching by {}\n",
                                report.source, report.frames, report.scored_from,
                                report.match == MatchBy::Floor ? "floor distance" : "IoU");
  out += fmt::format("{:<9} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>8} {:>8}", "model", "prec",
                     "recall", "f1", "mota", "motp", "idf1", "idsw", "ms p50", "ms p99");
  if (foreground) out += fmt::format(" {:>6} {:>8}", "fg F", "recover");
  out += "\n";
  auto row = [&](const VariantResult& r) {
    if (!report.has_ground_truth) {  // no scores to show: say so rather than print zeros
      out +=
          fmt::format("{:<9} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>8.2f} {:>8.2f}\n", r.name,
                      "n/a", "n/a", "n/a", "n/a", "n/a", "n/a", "n/a", r.ms_median, r.ms_p99);
      return;
    }
    out += fmt::format(
        "{:<9} {:>6.3f} {:>6.3f} {:>6.3f} {:>6.3f} {:>6.3f} {:>6.3f} {:>5} {:>8.2f} "
        "{:>8.2f}",
        r.name, r.detection.precision, r.detection.recall, r.detection.f1, r.tracking.mota,
        r.tracking.motp, r.tracking.idf1, r.tracking.id_switches, r.ms_median, r.ms_p99);
    if (foreground) out += fmt::format(" {:>6.3f} {:>8}", r.fg.fmeasure, r.fg.recovery_frames);
    out += "\n";
  };
  row(report.main);
  for (const VariantResult& r : report.comparison) row(r);
  if (report.size_fit) {
    const SizeFit& f = *report.size_fit;
    out += fmt::format(
        "size model: camera {:.2f} m high, tilt {:.1f} deg, focal {:.0f} px, nadir ({:.0f}, "
        "{:.0f}) px, from {} people ({:.0f} % agree)\n",
        f.camera_height_m, f.tilt_deg, f.focal_px, f.nadir_px.x, f.nadir_px.y, f.observations,
        100 * f.inlier_share);
  }
  if (report.points) {
    const PointScore& p = *report.points;
    out += fmt::format(
        "head points: precision {:.3f} recall {:.3f} f1 {:.3f}, count MAE {:.2f} (mean {:.1f} "
        "certain labels), {} labelled frames, {:.1f} px mean error\n",
        p.precision, p.recall, p.f1, p.count_mae, p.mean_certain, p.labelled_frames,
        p.match_error_px);
  }
  out += "stages (median ms):";
  for (const auto& [name, ms] : report.main.stage_median_ms)
    out += fmt::format(" {} {:.2f}", name, ms);
  out += "\n";
  return out;
}

}  // namespace throng::vision
