#pragma once
// The vision stage of the seed paper (seed 000, Figure 2) for one camera, as one object:
//   background (codebook + auxiliary codebook) -> foreground regions (blobs) -> tracking
// Each frame in, the current track set out, with the time each stage took. One thread calls
// process(); the runner (runner.hpp) puts it on its own thread next to the simulation.

#include <cstdint>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/blobs.hpp"
#include "throng/vision/calibration.hpp"
#include "throng/vision/codebook.hpp"
#include "throng/vision/error.hpp"
#include "throng/vision/frame.hpp"
#include "throng/vision/head_cnn.hpp"
#include "throng/vision/head_detector.hpp"
#include "throng/vision/shadows.hpp"
#include "throng/vision/size_model.hpp"
#include "throng/vision/tracker.hpp"
#include "throng/vision/tracks.hpp"

namespace throng::vision {

// Every tunable of the stage. Policy lives in a JSON file (content/vision/default.json, format
// in docs/vision.md); the defaults here are the published values the file starts from.
struct VisionConfig {
  CodebookParams codebook;
  ShadowParams shadows;
  SizeModelParams size_model;  // cameras without a camera file (size_model.hpp)
  BlobParams blobs;
  TrackerParams tracker;
  // "slbp": the head-and-shoulders detector finds people inside the foreground regions
  // (head_detector.hpp); "cnn": the learned head detector looks at the whole frame, with the
  // foreground as a prior (head_cnn.hpp); "blobs": the regions' own centroids and splits
  // (blobs.hpp), the fallback that needs no model.
  std::string detector = "slbp";
  HeadDetectorParams heads;
  std::filesystem::path head_model;  // empty: the shipped model (default_head_model_path)
  HeadCnnParams cnn;
  std::filesystem::path cnn_model;  // empty: the shipped network (default_head_cnn_path)
  int threads = 1;                  // background model row bands
  // Boxes of confirmed tracks are kept out of the auxiliary codebook, so that a person who
  // stands still is not learnt as background (the seed's aim: "without absorbing people").
  bool protect_tracks = true;
  float protect_margin_px = 6;
  // ... but only tracks that have moved this far from where they were born: a "person" who
  // never moved is more likely a ghost of the training (the floor under someone who stood
  // there), and protecting it would keep the ghost for ever.
  float protect_min_travel_m = 0.5f;
};

// JSON object with optional sections "codebook", "shadows", "size_model", "blobs", "tracker",
// "heads" and "cnn" (each with "model", a file name relative to the config file) and keys
// "detector", "threads", "protect_tracks", "protect_margin_px", "protect_min_travel_m". Unknown
// keys and wrong types are errors naming the JSON pointer; missing keys keep their defaults; values
// are range-checked by each part.
Result<VisionConfig> parse_vision_config(const std::string& json_text, const std::string& origin);
Result<VisionConfig> load_vision_config(const std::filesystem::path& file);
std::string vision_config_json(const VisionConfig& config);  // every key, for --print-config

struct StageTimes {  // milliseconds of the last process() call
  double background = 0, blobs = 0, heads = 0, tracking = 0, total = 0;
};

// The colour histogram of a detection's pixels that are set in `clean_mask` (tracks.hpp:
// Appearance); low-saturation pixels, which have no meaningful hue, go to brightness bins.
// `hsv` is scratch space.
void describe_appearance(const cv::Mat& bgr, const cv::Mat& clean_mask, Detection& detection,
                         cv::Mat& hsv);

// The people in a frame's cleaned foreground (0/255): the head detector's when given (it reads
// the frame in grey; `gray` is scratch), else the blobs'.
std::vector<Detection> find_people(const cv::Mat& bgr, const cv::Mat& clean_mask,
                                   const Calibration& calib, const BlobParams& blobs,
                                   HeadDetector* heads, cv::Mat& gray);

class Pipeline {
public:
  // With detector "slbp" or "cnn" the model file is loaded here: a missing or corrupt file is
  // an error naming it.
  static Result<Pipeline> create(Calibration calibration, VisionConfig config, cv::Size size);

  // A frame of another size than the pipeline's is refused (BadFrame); the model is untouched.
  Result<const TrackSet*> process(const Frame& frame);

  // A frame for the background model alone (no people found, nothing tracked): how a camera
  // that ran before a clip starts learns its floor (throng-eval --prime).
  Status learn_background(const Frame& frame);
  // Forgets every track (ids start again); the background is kept.
  void reset_tracks();
  // Starts a fresh background training (the operator's relearn-background: the floor changed
  // for good, a stage set was moved); the tracks are forgotten, as nothing is found while the
  // model trains. Track ids go on increasing.
  void relearn_background();
  // Another image <-> floor mapping (a size model learnt from the footage); the tracks are
  // reset, as their floor positions were in the old one.
  void set_calibration(Calibration calibration);
  // For a camera without a camera file: learn the person-size model from the foreground's
  // isolated people (size_model.hpp), fitted once enough are seen and refitted at growing
  // intervals; each fit that moves the camera noticeably replaces the calibration. A fit takes
  // about half a second: `in_background` runs it on a thread of its own while frames go on (a
  // live camera), and it lands at the first frame after it is done; otherwise it runs inside
  // the frame that asks for it, so a run over a file gives the same result every time.
  void learn_size_model(SizeFitParams params, bool in_background = false);
  [[nodiscard]] const std::optional<SizeFit>& size_fit() const { return size_fit_; }
  // Why no size model holds yet (too few isolated people seen, or the last fit's reason); Ok
  // once one does, or when none is being learnt.
  [[nodiscard]] Status size_model_status() const;

  // The last frame's foreground after morphological clean-up (0/255), and as the background
  // model gave it.
  [[nodiscard]] const cv::Mat& foreground() const { return foreground_; }
  [[nodiscard]] const cv::Mat& raw_foreground() const { return raw_foreground_; }
  // The last frame's pixels taken for cast shadows (255) and cleared from the foreground.
  [[nodiscard]] const cv::Mat& shadow_mask() const { return shadow_mask_; }
  [[nodiscard]] const std::vector<Detection>& detections() const { return detections_; }
  [[nodiscard]] const TrackSet& tracks() const { return tracker_.tracks(); }
  [[nodiscard]] const StageTimes& times() const { return times_; }
  [[nodiscard]] const CodebookModel& background() const { return background_; }
  [[nodiscard]] const Calibration& calibration() const { return calibration_; }
  // Counts the calibration's replacements (set_calibration, a size model's fit): a reader
  // that keeps a copy refreshes it when this changes.
  [[nodiscard]] uint64_t calibration_changes() const { return calibration_changes_; }
  [[nodiscard]] const VisionConfig& config() const { return config_; }
  // With detector "slbp"; nullopt otherwise.
  [[nodiscard]] const std::optional<HeadDetector>& head_detector() const { return heads_; }
  // With detector "cnn"; nullopt otherwise.
  [[nodiscard]] const std::optional<HeadCnn>& head_cnn() const { return cnn_; }

private:
  Pipeline(Calibration calibration, VisionConfig config, cv::Size size,
           std::optional<HeadDetector> heads, std::optional<HeadCnn> cnn);
  void update_protect_mask();
  [[nodiscard]] Status check_frame(const Frame& frame) const;

  Calibration calibration_;
  uint64_t calibration_changes_ = 0;
  VisionConfig config_;
  cv::Size size_;
  CodebookModel background_;
  Tracker tracker_;
  std::optional<HeadDetector> heads_;
  std::optional<HeadCnn> cnn_;
  cv::Mat gray_;
  cv::Mat raw_foreground_;
  cv::Mat foreground_;
  cv::Mat protect_;
  ShadowRemover shadows_;
  cv::Mat shadow_mask_;
  cv::Mat background_image_;  // the model's background, refreshed every few frames
  int64_t background_age_ = 1 << 30;
  cv::Mat hsv_;  // scratch for the detections' colour histograms
  struct TrackOrigin {
    cv::Point2f first;
    bool moved = false;
  };
  std::unordered_map<uint32_t, TrackOrigin> origins_;  // by track id, live tracks only
  std::vector<Detection> detections_;
  StageTimes times_;
  struct SizeLearning {
    SizeFitParams params;
    std::vector<PersonObservation> observations;
    int64_t frames_until_fit = 0;
    int64_t interval = 25;  // frames, doubling after each fit up to max_interval
    Status last{Ok{}};
    bool in_background = false;
    std::future<Result<SizeFit>> pending;  // a fit running in the background
  };
  std::optional<SizeLearning> size_learning_;
  std::optional<SizeFit> size_fit_;
  void update_size_model();
  void take_size_fit(Result<SizeFit> fit);
};

}  // namespace throng::vision
