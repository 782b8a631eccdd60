#pragma once
// Codebook background subtraction (Kim, Chalidabhongse, Harwood, Davis 2005, "Real-time
// foreground-background segmentation using codebook model"; docs ALGORITHMS.md §1) with the
// seed paper's auxiliary codebook (seed 000 §3.1.1) and the global illumination change test of
// seed 003.
//
// Per pixel, three small codebooks, each a fixed number of slots:
//   M  main (background) model: trained over the first `training_frames`, then maintained;
//   H  Kim's cache ("layered" model): pixels that match nothing in M (here: and are still, as
//      for A, and outside `protect`); a cache word matched `cache_add_frames` times moves to M,
//      one unseen for `cache_drop_frames` is dropped;
//   A  the seed's auxiliary codebook: learns only where nothing moves (frame difference below
//      `motion_threshold` in a 3x3 neighbourhood) and outside `protect`; every `aux_period`
//      frames its spurious words are dropped and the consistent ones merged into M. Where an M
//      word still matches, the auxiliary view of the pixel is that word's brightness range over
//      the cycle (two extra fields, kept by the vector pass); at the cycle's end the word takes
//      that range, so a slow dimming or brightening is followed (Kim's Imin/Imax only widen).
// A pixel is foreground when no word of M matches (H and A matches are still foreground).
//
// Matching (seed eqs. 1-3, squared, no sqrt or division per pixel): for input x and word v
//   colour:     |x|^2 |v|^2 - <x,v>^2 <= eps^2 |v|^2          (colordist(x, v) <= eps)
//   brightness: alpha^2 Imax^2 <= |x|^2 <= min(beta^2 Imax^2, Imin^2 / alpha^2)
// with Imin, Imax the smallest and largest brightness the word has matched.
//
// Memory layout (structure of arrays by slot): slot k of every pixel lies in plane k, each
// field its own plane of uint16 (mean colour in 8.8 fixed point, squared brightness / 4, hit
// count, last access time modulo 2^16). Slot 0 holds the pixel's most used word (words move
// one slot forward each time they match behind a less used one), so a background pixel
// touches 14 bytes of model and the slot-0 pass over a row vectorises. Rows are split into
// bands, one per thread; every per-pixel decision depends only on that pixel (and the two
// frames around it), so the output is the same for any thread count.
//
// Backends (CodebookParams::backend): "cpu", this file's model on row bands of threads, or
// "gpu", the same model per pixel on OpenGL 4.3 compute shaders (codebook_gpu.hpp: one
// invocation per pixel, the seed's Figure 6; the frame uploaded once per apply(), the mask read
// back). Where no GPU context can be made the model logs why and runs on the CPU; backend()
// says which one runs. The two agree statistically, not bitwise (float order and rounding).
//
// Errors: the constructor throws std::invalid_argument for parameters that fail validate()
// (a programming or configuration error: call validate() on config first); apply() returns a
// Status (BadFrame for a frame of the wrong size or type, BadInput for a bad protect mask)
// and leaves the model untouched.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "throng/vision/error.hpp"

namespace throng::vision {

enum class CodebookBackend : uint8_t { Cpu = 0, Gpu = 1 };
[[nodiscard]] const char* to_string(CodebookBackend backend);  // "cpu", "gpu"
[[nodiscard]] std::optional<CodebookBackend> parse_codebook_backend(std::string_view name);

// Every tunable of the model. Frames are the unit of time (the model does not see the clock):
// at 30 fps, 30 frames = 1 s. Colour values are 8-bit channel units (0..255).
struct CodebookParams {
  // Brightness bounds (Kim 2005): a word matches brightness in [alpha*Imax, min(beta*Imax,
  // Imin/alpha)]. alpha in [0.4, 0.7] (published typical 0.5-0.6): lower = tolerates deeper
  // shadows, misses dark people on light floors. beta in [1.1, 1.5] (typical 1.2-1.3).
  // 0.6 measured best on the synthetic camera (foreground F 0.93 vs 0.88 at 0.5: neutral
  // clothes on a grey floor differ mostly in brightness); shadows (~0.67 of the floor) stay in.
  float alpha = 0.6f;
  float beta = 1.25f;
  // Dark-pixel guard (not in Kim 2005), brightness units [0, 64]: the brightness window is
  // widened to at least [Imin^2 - d^2, Imax^2 + d^2] in squared terms, so near-black pixels,
  // whose alpha/beta window is narrower than sensor noise, do not flicker to foreground. Its
  // effect on a pixel of brightness 100 or more is under 0.5 brightness units.
  float dark_margin = 10.0f;
  // Colour distortion thresholds in channel units, (0, 64]. eps1 while training (words form),
  // eps2 for detection (Kim: "usually a bit larger"). Sensor noise of sigma ~3 per channel
  // gives colordist ~4; 8/10 leaves headroom without absorbing similar clothing.
  // Measured: eps2 10 gives F 0.93 against 0.91 at 15 (and 0.94 at 8, with more noise specks).
  float eps1 = 8.0f;
  float eps2 = 10.0f;
  // Training length N in frames, [1, 30000]; the mask is all background until it ends.
  // Words whose maximum negative run length exceeds training_max_gap (T_M, published N/2;
  // 0 = N/2) are pruned at the end, so people walking through training are not learned.
  // A floor seen in at least half of the frames has a run of at most N/2 and survives.
  // With a crowd present, words of people who pass often (dark clothes, one after another)
  // have short runs too: a word matched in fewer than training_min_share of the frames is
  // pruned as well, unless it is the pixel's most frequent (the most frequent word is the
  // per-pixel robust estimate of the floor: a temporal mode). [0, 1], 0 = Kim's rule alone.
  int training_frames = 100;
  int training_max_gap = 0;
  float training_min_share = 0.25f;
  // Slots per pixel (fixed; memory is slots x 14 bytes x pixels per codebook).
  int max_codewords = 4;    // M, [1, 8]
  int cache_codewords = 2;  // H, [0, 4]; 0 disables Kim's layered maintenance
  int aux_codewords = 2;    // A, [0, 4]; 0 disables the auxiliary codebook
  // Kim's layered maintenance, in frames: a cache word matched cache_add_frames times (T_add)
  // without a gap longer than cache_drop_frames (T_H) moves to M; M words not matched for
  // delete_frames (T_delete) are dropped. [1, 60000] each; T_add > T_H.
  // 90 s: a parked object, not a person pausing or standing to watch (a person who stands
  // still must not become floor within a minute).
  int cache_add_frames = 2700;
  int cache_drop_frames = 30;  // 1 s
  int delete_frames = 9000;    // 5 min
  // Auxiliary codebook (seed): learns where nothing moves; every aux_period frames
  // ([2, 30000]) words with a gap longer than aux_max_gap frames (seen inconsistently) are
  // dropped and words matched at least aux_min_hits times are merged into M (the rest wait).
  int aux_period = 60;  // 2 s
  int aux_max_gap = 10;
  int aux_min_hits = 30;
  // "No motion": the largest per-channel |x_t - x_{t-1}| over the 3x3 neighbourhood is below
  // this (channel units, [1, 255]).
  int motion_threshold = 12;
  // Mean colour running average weight 1/min(f+1, mean_max_weight): Kim's exact average for
  // young words, an exponential average of ~mean_max_weight frames for old ones (so the mean
  // follows drift). [2, 4096].
  int mean_max_weight = 256;
  // Global illumination change (seed 003): more than global_fraction (published 2/3) of the
  // pixels are foreground and the foreground count changed by less than global_count_change
  // (fraction of the count) since the previous frame. The model is then re-adapted at once:
  // every M word is rescaled by the per-channel gain between the frame and the model's
  // background: a quadratic surface in x, y fitted by least squares to the ratios of
  // gain_cell x gain_cell pixel cells, refitted without outlier cells (people, however many
  // stand together, do not bias it), and the frame is classified again. If another global change
  // follows within readapt_frames (the change was not a gain), the model is relearnt from
  // the current frame and for the next readapt_frames frames the auxiliary codebook merges,
  // every frame, the words seen readapt_min_hits times (the floor where people stood at the
  // relearn, once they walk off).
  float global_fraction = 2.0f / 3.0f;  // (0, 1]
  float global_count_change = 0.1f;     // [0, 1]
  int gain_cell = 16;                   // pixels, [4, 128]
  int readapt_frames = 30;              // [2, 600]
  int readapt_min_hits = 8;             // [1, readapt_frames]
  // Where the model runs ("cpu" | "gpu" in the vision config); "gpu" falls back to the CPU,
  // with a warning naming the reason, where no OpenGL 4.3 compute context can be made.
  CodebookBackend backend = CodebookBackend::Cpu;
};

struct CodebookStats {
  int64_t frames = 0;                     // frames applied (accepted) so far
  bool training = true;                   // still in the training period
  int64_t global_changes = 0;             // global illumination changes detected
  int64_t last_global_change_frame = -1;  // frame index (0-based) of the last one, -1 none
  int64_t relearns = 0;                   // of those, how many relearnt from scratch
  bool readapting = false;                // inside the readapt window after a relearn
  int64_t foreground_pixels = 0;          // in the last mask
  double foreground_fraction = 0;         // of the image, last mask
  double mean_codewords = 0;              // mean M words per pixel (updated every aux cycle)
  int64_t aux_merged = 0;                 // auxiliary words merged into M, total
  int64_t aux_refreshed = 0;   // M words given the brightness range of an aux cycle, total
  int64_t cache_promoted = 0;  // cache words moved to M, total
  int64_t deleted = 0;         // M words dropped as stale (T_delete), total
};

class CodebookGpu;  // codebook_gpu.hpp (private)

class CodebookModel {
public:
  // threads: row bands processed in parallel, [1, 64] (clamped); 1 runs on the caller only.
  // With params.backend Gpu the model runs on a compute context of its own (threads unused),
  // or, where none can be made, on the CPU after a warning (backend(), backend_info()). A GPU
  // that fails later (a lost context) hands over to a CPU model, which trains afresh from that
  // frame (the GPU's model cannot be read back then): stats() start again from frame 0.
  CodebookModel(cv::Size size, CodebookParams params, int threads = 1);
  ~CodebookModel();
  CodebookModel(const CodebookModel&) = delete;
  CodebookModel& operator=(const CodebookModel&) = delete;
  CodebookModel(CodebookModel&&) noexcept;
  CodebookModel& operator=(CodebookModel&&) noexcept;

  // BadInput naming the first bad field (and size not positive / too large).
  [[nodiscard]] static Status validate(const CodebookParams& params, cv::Size size);

  // Classifies one BGR frame (CV_8UC3, the model's size) and updates the model. fg_mask is
  // (re)allocated as CV_8UC1 of the frame's size: 255 foreground, 0 background (all 0 during
  // training). protect: empty or CV_8UC1 of the frame's size; nonzero pixels (tracked people)
  // are never learnt by the cache or the auxiliary codebook.
  [[nodiscard]] Status apply(const cv::Mat& bgr, cv::Mat& fg_mask, const cv::Mat& protect = {});

  [[nodiscard]] const CodebookStats& stats() const;
  [[nodiscard]] const CodebookParams& params() const;
  [[nodiscard]] cv::Size size() const;
  // The background as the mean of each pixel's slot-0 word (CV_8UC3), for display and tests.
  [[nodiscard]] cv::Mat background_image() const;

  // The backend in use (Cpu after a fallback) and one line about it for logs: "gpu: <device>",
  // "cpu, N threads", or "cpu, N threads (gpu unavailable: <reason>)".
  [[nodiscard]] CodebookBackend backend() const;
  [[nodiscard]] const std::string& backend_info() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;        // the CPU model, or null
  std::unique_ptr<CodebookGpu> gpu_;  // the GPU model, or null
  std::string backend_info_;
  int threads_ = 1;
};

// Match maths of one word, exposed for tests and for callers that classify single pixels.
// Squared brightness of a BGR pixel (seed eq. 1).
[[nodiscard]] inline float brightness_sq(cv::Vec3f x) {
  return x.dot(x);
}
// Squared colour distortion of x from the word colour v (seed eqs. 2-3):
// |x|^2 - <x,v>^2 / |v|^2; |x|^2 when v is black.
[[nodiscard]] float colour_distortion_sq(cv::Vec3f x, cv::Vec3f v);
// Kim's brightness test with the word's smallest and largest matched brightness.
[[nodiscard]] bool brightness_in_bounds(float brightness, float i_min, float i_max, float alpha,
                                        float beta);

}  // namespace throng::vision
