#pragma once
// The frame-level part of the codebook model (codebook.hpp), shared by the CPU model
// (codebook.cpp) and the GPU model (codebook_gpu.cpp), which differ only in how they do the
// per-pixel work: when a frame is a global illumination change (seed 003) and which response
// it gets, when the auxiliary codebook's cycle ends, and the gain surface of a compensation.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include <opencv2/core.hpp>

#include "throng/vision/codebook.hpp"

namespace throng::vision::detail {

// Matches a word needs in the training to stay when it is not its pixel's most frequent
// (CodebookParams::training_min_share). The epsilon keeps 0.3 of 100 frames at 30: the share
// is a float, 0.3f * 100 is 30.000001.
inline int training_min_hits(const CodebookParams& p) {
  return static_cast<int>(
      std::ceil(static_cast<double>(p.training_min_share) * p.training_frames - 1e-4));
}

// Per pixel and channel (CV_32FC3 of the frame's size): the gain between the frame and the
// model's background (both CV_8UC3), a quadratic surface in x, y fitted by least squares to
// gain_cell x gain_cell cell averages, refitted without outlier cells.
[[nodiscard]] cv::Mat gain_field(const cv::Mat& bgr, const cv::Mat& background, int gain_cell);

// The schedule of one model. Frames are CodebookStats::frames of the frame being applied.
class FrameSchedule {
public:
  enum class Change : uint8_t { None, Gain, Relearn };

  // Training ended with this frame: the first aux cycle starts with the next one.
  void training_done(const CodebookStats& st) { aux_cycle_start_ = st.frames + 1; }

  // After detection found `unmatched` foreground pixels of `total`: a global change when more
  // than global_fraction are foreground and their count changed by less than
  // global_count_change since the last frame. Its response: Gain (rescale the model by the
  // fitted gain), or Relearn when it follows another within readapt_frames (the change was not
  // a gain), which also opens the readapt window. Counts the change in `st`.
  Change global_change(const CodebookParams& p, int64_t unmatched, int64_t total,
                       CodebookStats& st) {
    const bool global =
        static_cast<double>(unmatched) > p.global_fraction * static_cast<double>(total) &&
        prev_unmatched_ >= 0 &&
        static_cast<double>(std::abs(unmatched - prev_unmatched_)) <
            p.global_count_change * static_cast<double>(unmatched);
    prev_unmatched_ = unmatched;
    if (!global) return Change::None;
    const bool again = st.last_global_change_frame >= 0 &&
                       st.frames - st.last_global_change_frame <= p.readapt_frames;
    if (again) ++st.relearns;
    ++st.global_changes;
    st.last_global_change_frame = st.frames;
    // After a relearn the places where people stood are in the model: a short aux cycle
    // replaces them with the floor once they walk off. (Not after a gain compensation: its
    // model is right, and a short cycle would learn the insides of slow, flat-coloured people.)
    readapt_end_ = again ? st.frames + p.readapt_frames : -1;
    return again ? Change::Relearn : Change::Gain;
  }

  // Does this frame end an aux cycle (the regular one, or every frame of the readapt window)?
  // The hits a word needs to be merged, or 0 for no cycle end.
  [[nodiscard]] int aux_cycle_hits(const CodebookParams& p, const CodebookStats& st) const {
    const bool regular_end = (st.frames + 1 - aux_cycle_start_) % p.aux_period == 0;
    const bool readapt_window = readapt_end_ >= 0;
    if (p.aux_codewords <= 0 || !(regular_end || readapt_window)) return 0;
    return readapt_window ? p.readapt_min_hits : p.aux_min_hits;
  }

  // The end of a detection frame: the readapt window closes after its last frame; the stats
  // take the frame's foreground.
  void end_frame(int64_t unmatched, int64_t total, CodebookStats& st) {
    if (readapt_end_ >= 0 && st.frames >= readapt_end_) readapt_end_ = -1;
    st.readapting = readapt_end_ >= 0;
    st.foreground_pixels = unmatched;
    st.foreground_fraction = static_cast<double>(unmatched) / static_cast<double>(total);
  }

private:
  int64_t prev_unmatched_ = -1;
  int64_t readapt_end_ = -1;  // frame whose end closes the short aux cycle, -1 none
  int64_t aux_cycle_start_ = 0;
};

}  // namespace throng::vision::detail
