// throng-bench-vision: the whole vision stage per 640x480 frame of the synthetic camera with
// 15 people (codebook + auxiliary codebook, clean-up, detection by the S-LBP/SVM head detector
// or by blobs, Lucas-Kanade + Kalman tracker), 1 and 2 background threads; the head detector
// alone over the regions of interest of the same frames; and the background models alone: the
// codebook against OpenCV's MOG2 and KNN; the learned head detector (detector "cnn") alone and
// in the whole stage at 640x360 and 1280x720, on one core. Frames are rendered before timing;
// every model first sees the 100 training frames, then 200 frames are timed in a loop.
// Run: throng-bench-vision --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include "throng/vision/pipeline.hpp"
#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;

namespace {

struct Footage {
  std::vector<tv::Frame> frames;
  tv::Calibration calibration;
};

const Footage& footage() {
  static const Footage f = [] {
    Footage out;
    tv::SyntheticSource source(*tv::parse_synthetic_options("people=15,seed=7,frames=300"));
    out.calibration = source.calibration();
    while (auto frame = source.next()) out.frames.push_back(std::move(*frame));
    return out;
  }();
  return f;
}

constexpr size_t kTraining = 100;

// For the learned detector: 15 people seen from 12 m, heads small enough (about 5 px at
// 640x360, 11 px at 1280x720) that the network runs at its full pixel budget, its slowest.
const Footage& wide_footage(int width) {
  static std::map<int, Footage> cache;
  auto it = cache.find(width);
  if (it != cache.end()) return it->second;
  Footage out;
  tv::SyntheticSource source(*tv::parse_synthetic_options(
      "people=15,seed=7,frames=300,camera_height=12,width=" + std::to_string(width) +
      ",height=" + std::to_string(width * 9 / 16)));
  out.calibration = source.calibration();
  while (auto frame = source.next()) out.frames.push_back(std::move(*frame));
  return cache.emplace(width, std::move(out)).first->second;
}

void BM_VisionStage(benchmark::State& state) {
  const Footage& f = footage();
  tv::VisionConfig config;
  config.threads = static_cast<int>(state.range(0));
  config.detector = state.range(1) ? "slbp" : "blobs";
  state.SetLabel(config.detector);
  auto pipeline = tv::Pipeline::create(f.calibration, config, f.frames[0].image.size());
  if (!pipeline) {
    state.SkipWithError(pipeline.error().message.c_str());
    return;
  }
  for (size_t i = 0; i < kTraining; ++i) (void)pipeline->process(f.frames[i]);
  size_t i = kTraining;
  double tracks = 0;
  for (auto _ : state) {
    auto set = pipeline->process(f.frames[i]);
    benchmark::DoNotOptimize(set);
    if (set) tracks += static_cast<double>((*set)->tracks.size());
    if (++i == f.frames.size()) {
      // Wrap onto the trained model; the tracker sees a jump and recovers.
      i = kTraining;
    }
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["tracks"] = tracks / static_cast<double>(state.iterations());
}
BENCHMARK(BM_VisionStage)
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The head detector alone on one core: the pipeline (untimed) gives each frame's cleaned
// foreground, then detect() searches its regions.
void BM_HeadDetection(benchmark::State& state) {
  const Footage& f = footage();
  tv::VisionConfig config;
  auto pipeline = tv::Pipeline::create(f.calibration, config, f.frames[0].image.size());
  if (!pipeline) {
    state.SkipWithError(pipeline.error().message.c_str());
    return;
  }
  tv::HeadDetector detector = *pipeline->head_detector();
  for (size_t i = 0; i < kTraining; ++i) (void)pipeline->process(f.frames[i]);
  // Foregrounds and grey images of the timed frames, made before timing.
  std::vector<cv::Mat> grays, masks;
  for (size_t i = kTraining; i < f.frames.size(); ++i) {
    (void)pipeline->process(f.frames[i]);
    masks.push_back(pipeline->foreground().clone());
    cv::Mat g;
    cv::cvtColor(f.frames[i].image, g, cv::COLOR_BGR2GRAY);
    grays.push_back(g);
  }
  size_t i = 0;
  double heads = 0, windows = 0;
  for (auto _ : state) {
    auto d = detector.detect(grays[i], masks[i], f.calibration);
    benchmark::DoNotOptimize(d);
    heads += static_cast<double>(d.size());
    windows += static_cast<double>(detector.windows_scored());
    if (++i == grays.size()) i = 0;
  }
  state.counters["heads"] = heads / static_cast<double>(state.iterations());
  state.counters["windows"] = windows / static_cast<double>(state.iterations());
}
BENCHMARK(BM_HeadDetection)->Unit(benchmark::kMillisecond)->UseRealTime();

// A pipeline with the learned detector that has seen the training frames of `f`; nullopt, with
// the benchmark marked skipped, when it cannot be made.
std::optional<tv::Pipeline> trained_cnn_pipeline(benchmark::State& state, const Footage& f) {
  tv::VisionConfig config;
  config.detector = "cnn";
  auto pipeline = tv::Pipeline::create(f.calibration, config, f.frames[0].image.size());
  if (!pipeline) {
    state.SkipWithError(pipeline.error().message.c_str());
    return std::nullopt;
  }
  for (size_t i = 0; i < kTraining; ++i) (void)pipeline->process(f.frames[i]);
  return std::move(*pipeline);
}

// The learned detector alone, one core: the network on the frame at its chosen scale, peaks,
// the foreground prior (masks made before timing).
void BM_HeadDetectionCnn(benchmark::State& state) {
  cv::setNumThreads(1);
  const Footage& f = wide_footage(static_cast<int>(state.range(0)));
  auto pipeline = trained_cnn_pipeline(state, f);
  if (!pipeline) return;
  tv::HeadCnn detector = *pipeline->head_cnn();
  std::vector<cv::Mat> masks;
  for (size_t i = kTraining; i < f.frames.size(); ++i) {
    (void)pipeline->process(f.frames[i]);
    masks.push_back(pipeline->foreground().clone());
  }
  size_t i = 0;
  double heads = 0;
  for (auto _ : state) {
    auto d = detector.detect(f.frames[kTraining + i].image, masks[i], f.calibration, true);
    benchmark::DoNotOptimize(d);
    heads += static_cast<double>(d.size());
    if (++i == masks.size()) i = 0;
  }
  state.counters["heads"] = heads / static_cast<double>(state.iterations());
  state.counters["input_w"] = detector.last_input().width;
  state.counters["input_h"] = detector.last_input().height;
  cv::setNumThreads(-1);
}
BENCHMARK(BM_HeadDetectionCnn)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole stage with the learned detector, one core.
void BM_VisionStageCnn(benchmark::State& state) {
  cv::setNumThreads(1);
  const Footage& f = wide_footage(static_cast<int>(state.range(0)));
  auto pipeline = trained_cnn_pipeline(state, f);
  if (!pipeline) return;
  size_t i = kTraining;
  double tracks = 0, background = 0, heads = 0, tracking = 0;
  for (auto _ : state) {
    auto set = pipeline->process(f.frames[i]);
    benchmark::DoNotOptimize(set);
    if (set) tracks += static_cast<double>((*set)->tracks.size());
    background += pipeline->times().background;
    heads += pipeline->times().heads;
    tracking += pipeline->times().tracking;
    if (++i == f.frames.size()) i = kTraining;
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["tracks"] = tracks / n;
  state.counters["bg_ms"] = background / n;
  state.counters["heads_ms"] = heads / n;
  state.counters["tracking_ms"] = tracking / n;
  cv::setNumThreads(-1);
}
BENCHMARK(BM_VisionStageCnn)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Codebook(benchmark::State& state) {
  const Footage& f = footage();
  tv::CodebookModel model(f.frames[0].image.size(), tv::CodebookParams{},
                          static_cast<int>(state.range(0)));
  cv::Mat mask;
  for (size_t i = 0; i < kTraining; ++i) (void)model.apply(f.frames[i].image, mask);
  size_t i = kTraining;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.apply(f.frames[i].image, mask));
    if (++i == f.frames.size()) i = kTraining;
  }
}
BENCHMARK(BM_Codebook)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

template <class Make>
void run_opencv(benchmark::State& state, Make make) {
  const Footage& f = footage();
  cv::setNumThreads(1);  // one core, like the codebook's Arg(1)
  cv::Ptr<cv::BackgroundSubtractor> model = make();
  cv::Mat mask;
  for (size_t i = 0; i < kTraining; ++i) model->apply(f.frames[i].image, mask);
  size_t i = kTraining;
  for (auto _ : state) {
    model->apply(f.frames[i].image, mask);
    benchmark::DoNotOptimize(mask.data);
    if (++i == f.frames.size()) i = kTraining;
  }
}

void BM_MOG2(benchmark::State& state) {
  run_opencv(state, [] { return cv::createBackgroundSubtractorMOG2(); });
}
BENCHMARK(BM_MOG2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_KNN(benchmark::State& state) {
  run_opencv(state, [] { return cv::createBackgroundSubtractorKNN(); });
}
BENCHMARK(BM_KNN)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
