// Reconnect backoff: doubles from the minimum, capped at the maximum, jittered within half.

#include <gtest/gtest.h>

#include "backoff.hpp"

namespace {

using throng::client::detail::backoff_delay_s;

TEST(ClientBackoff, DoublesFromTheMinimumUpToTheMaximum) {
  // No jitter drawn (u = 1): the plain exponential schedule.
  EXPECT_DOUBLE_EQ(backoff_delay_s(0.25, 5.0, 0, 1.0), 0.25);
  EXPECT_DOUBLE_EQ(backoff_delay_s(0.25, 5.0, 1, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(backoff_delay_s(0.25, 5.0, 3, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(backoff_delay_s(0.25, 5.0, 5, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(backoff_delay_s(0.25, 5.0, 4000, 1.0), 5.0);
}

TEST(ClientBackoff, JitterKeepsAtLeastHalfTheDelay) {
  for (unsigned attempt = 0; attempt < 10; ++attempt) {
    const double full = backoff_delay_s(0.25, 5.0, attempt, 1.0);
    EXPECT_DOUBLE_EQ(backoff_delay_s(0.25, 5.0, attempt, 0.0), full / 2);
    const double mid = backoff_delay_s(0.25, 5.0, attempt, 0.5);
    EXPECT_GT(mid, full / 2);
    EXPECT_LT(mid, full);
  }
}

TEST(ClientBackoff, NonsenseBoundsStayFiniteAndNonNegative) {
  EXPECT_DOUBLE_EQ(backoff_delay_s(-1.0, -5.0, 3, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(backoff_delay_s(2.0, 1.0, 0, 1.0), 2.0);  // max below min: min wins
}

}  // namespace
