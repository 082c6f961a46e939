// The trapezoidal speed profile along a path (speed_profile.h).
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/speed_profile.h"
#include "test_fixtures.h"

namespace odd {
namespace {

TEST(TrapezoidalProfile, RespectsLimitsAndEndsAtRest) {
  for (auto [len, v0] : {std::pair{10.0, 0.0}, {0.5, 0.0}, {10.0, 0.8}, {10.0, 1.6}}) {
    const TrapezoidalProfile p(len, v0, 1.0, 0.5);
    EXPECT_TRUE(p.withinLimits());
    const double dt = 1e-3;
    double prev_v = p.v(0);
    EXPECT_NEAR(prev_v, v0, 1e-12);
    for (double t = dt; t < p.duration() + 0.1; t += dt) {
      const double v = p.v(t);
      EXPECT_LE(v, std::max(1.0, v0) + 1e-12);
      EXPECT_LE(std::abs(v - prev_v) / dt, 0.5 + 1e-9);
      EXPECT_NEAR((p.s(t) - p.s(t - dt)) / dt, 0.5 * (v + prev_v), 1e-6);  // s' = v
      prev_v = v;
    }
    EXPECT_NEAR(p.s(p.duration()), len, 1e-9);
    EXPECT_EQ(p.v(p.duration() + 1.0), 0.0);
  }
}

TEST(TrapezoidalProfile, FlagsAStopItCannotMakeAndRejectsBadInput) {
  const TrapezoidalProfile p(0.1, 2.0, 2.0, 0.5);  // needs 4 m to stop
  EXPECT_FALSE(p.withinLimits());
  EXPECT_NEAR(p.s(p.duration()), 0.1, 1e-12);
  EXPECT_THROW(TrapezoidalProfile(1.0, 0.0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(TrapezoidalProfile(1.0, 0.0, 1.0, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace odd
