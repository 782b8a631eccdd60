#pragma once
// Keeps a headless recording's duration real. The run of `seconds` at `fps` has
// round(seconds × fps) slots, slot k at k / fps. Each rendered frame fills every slot whose
// time has come since the previous frame: when rendering keeps up that is one slot, when it
// falls behind the frame is repeated, so the video plays at wall-clock speed whatever the
// machine managed. Pure: the caller passes the elapsed time.

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace throng::client_app {

class FramePacer {
public:
  FramePacer(double fps, double seconds)
      : fps_(fps > 0 ? fps : 1),
        total_(std::max<size_t>(
            1, static_cast<size_t>(std::llround(std::max(0.0, seconds) * fps_)))) {}

  [[nodiscard]] size_t total() const { return total_; }
  [[nodiscard]] size_t filled() const { return filled_; }
  [[nodiscard]] bool done() const { return filled_ >= total_; }
  // When the next slot starts (s since the run began): sleep until then, then render.
  [[nodiscard]] double next_slot_s() const { return static_cast<double>(filled_) / fps_; }

  // A frame rendered `elapsed_s` into the run: how many slots it fills (≥ 1 until done; the
  // caller writes it that many times). A frame rendered before its slot still fills one.
  size_t fill(double elapsed_s) {
    if (done()) return 0;
    // Slots 0..due-1 have begun; the small epsilon keeps a frame exactly on time in its slot.
    const double begun = std::floor(std::max(0.0, elapsed_s) * fps_ + 1e-9) + 1.0;
    const size_t due = std::min(total_, std::max(filled_ + 1, static_cast<size_t>(begun)));
    const size_t n = due - filled_;
    filled_ = due;
    return n;
  }

private:
  double fps_;
  size_t total_;
  size_t filled_ = 0;
};

}  // namespace throng::client_app
