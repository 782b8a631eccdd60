// Headless frame pacing: the video has round(seconds × fps) frames whatever the machine
// managed, a late frame is repeated for the slots it missed, an early one fills one slot.

#include <gtest/gtest.h>

#include "frame_pacer.hpp"

namespace {

using throng::client_app::FramePacer;

TEST(ClientAppPacer, OnTimeFramesFillOneSlotEach) {
  FramePacer p(30, 2);
  EXPECT_EQ(p.total(), 60u);
  size_t written = 0;
  while (!p.done()) {
    const double t = p.next_slot_s();  // rendered exactly on time
    EXPECT_EQ(p.fill(t), 1u);
    ++written;
  }
  EXPECT_EQ(written, 60u);
  EXPECT_EQ(p.fill(99), 0u);  // done: nothing more
}

TEST(ClientAppPacer, LateFramesAreRepeatedSoTheDurationStaysReal) {
  FramePacer p(10, 1);  // slots at 0, 0.1, ..., 0.9
  EXPECT_EQ(p.fill(0.0), 1u);
  EXPECT_EQ(p.fill(0.35), 3u);  // slots 1, 2, 3 have begun
  EXPECT_DOUBLE_EQ(p.next_slot_s(), 0.4);
  EXPECT_EQ(p.fill(0.39), 1u);  // early for slot 4: still one frame
  EXPECT_EQ(p.fill(5.0), 5u);   // far behind: the rest, never past the end
  EXPECT_TRUE(p.done());
  EXPECT_EQ(p.filled(), 10u);
}

TEST(ClientAppPacer, ShortAndOddRuns) {
  EXPECT_EQ(FramePacer(30, 0).total(), 1u);  // at least one frame
  EXPECT_EQ(FramePacer(24, 0.5).total(), 12u);
  EXPECT_EQ(FramePacer(0, 3).total(), 3u);  // a nonsense rate counts as 1 fps
  FramePacer p(30, 1);
  EXPECT_EQ(p.fill(-1), 1u);  // a clock before the start fills the first slot
}

}  // namespace
