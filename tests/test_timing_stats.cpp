// The lateness histograms of the real-time loops (src/link/timing_stats.cpp): percentiles as
// bin upper edges capped by the exact maximum, values beyond the bins, early wake-ups and NaN
// counted as on time, reset and the empty case.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/link/timing_stats.h"

namespace odd::link {
namespace {

TEST(TimingStats, PercentilesOfAKnownDistribution) {
  TimingStats t(1000);
  for (int i = 0; i < 1000; ++i) t.record(i < 990 ? 10.2 : 500.0);
  const Percentiles p = t.percentiles();
  EXPECT_DOUBLE_EQ(p[0], 10.2);
  EXPECT_DOUBLE_EQ(p[1], 11.0);  // bin upper edge
  EXPECT_DOUBLE_EQ(p[2], 11.0);  // the 990th value
  EXPECT_DOUBLE_EQ(p[3], 500.0);
  EXPECT_DOUBLE_EQ(p[4], 500.0);
  t.record(5e6);  // beyond the bins: still the exact maximum
  EXPECT_DOUBLE_EQ(t.percentiles()[4], 5e6);
}

TEST(TimingStats, EmptyIsAllZeroAndResetEmpties) {
  TimingStats t(100);
  EXPECT_EQ(t.count(), 0u);
  EXPECT_EQ(t.percentiles(), Percentiles{});
  t.record(42.5);
  t.record(7.0);
  EXPECT_EQ(t.count(), 2u);
  EXPECT_DOUBLE_EQ(t.percentiles()[0], 7.0);
  t.reset();
  EXPECT_EQ(t.count(), 0u);
  EXPECT_EQ(t.percentiles(), Percentiles{});
  t.record(3.0);  // after a reset the minimum is the new sample's, not the old 7 us
  EXPECT_DOUBLE_EQ(t.percentiles()[0], 3.0);
  EXPECT_DOUBLE_EQ(t.percentiles()[4], 3.0);
}

TEST(TimingStats, EarlyWakeUpsAndNanCountAsOnTime) {
  TimingStats t(100);
  t.record(-12.0);
  t.record(std::nan(""));
  t.record(1.5);
  EXPECT_EQ(t.count(), 3u);
  const Percentiles p = t.percentiles();
  EXPECT_DOUBLE_EQ(p[0], 0.0);
  EXPECT_DOUBLE_EQ(p[1], 1.0);  // the median is in the first bin [0, 1)
  EXPECT_DOUBLE_EQ(p[4], 1.5);
}

TEST(TimingStats, ThePercentilesAreOrderedOnAnyData) {
  TimingStats t(2000);
  unsigned x = 12345;
  for (int i = 0; i < 20000; ++i) {
    x = x * 1103515245u + 12345u;
    t.record(static_cast<double>(x % 3000u) * 0.7);  // some beyond the bins
  }
  const Percentiles p = t.percentiles();
  for (int i = 0; i < 4; ++i) EXPECT_LE(p[i], p[i + 1]) << i;
}

}  // namespace
}  // namespace odd::link
