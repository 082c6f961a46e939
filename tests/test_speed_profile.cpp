// The speed profiles along a path (speed_profile.h): the trapezoid; the bounded profile, which
// with constant limits is the trapezoid and under varying ones keeps each of them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>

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

BoundedProfile constantLimits(double length, double v0, double ds, double v_max, double a_max) {
  return BoundedProfile(
      length, v0, ds, [=](double) { return v_max; },
      [=](double, double) {
        return BoundedProfile::Accelerations{a_max, a_max};
      });
}

TEST(BoundedProfile, WithConstantLimitsItIsTheTrapezoid) {
  for (auto [len, v0, ds] : {std::tuple{10.0, 0.0, 0.02},
                             {0.5, 0.0, 0.02},
                             {10.0, 0.8, 0.03},
                             {1.3, 0.4, 0.5},
                             {0.3, 0.0, 1.0}}) {
    const TrapezoidalProfile t(len, v0, 1.0, 0.5);
    const BoundedProfile b = constantLimits(len, v0, ds, 1.0, 0.5);
    EXPECT_TRUE(b.withinLimits());
    EXPECT_NEAR(b.duration(), t.duration(), 1e-9) << len << " " << v0 << " " << ds;
    EXPECT_NEAR(b.length(), len, 1e-12);
    for (double x = 0.0; x <= t.duration() + 0.1; x += 0.01) {
      ASSERT_NEAR(b.s(x), t.s(x), 1e-9) << len << " " << v0 << " at " << x;
      ASSERT_NEAR(b.v(x), t.v(x), 1e-9) << len << " " << v0 << " at " << x;
    }
  }
}

TEST(BoundedProfile, KeepsALimitThatVariesAlongThePathAndWithTheSpeed) {
  // A speed limit dipping to 0.3 m/s halfway, and an acceleration falling with the speed.
  auto v_max = [](double s) { return 1.0 - 0.7 * std::exp(-std::pow((s - 2.5) / 0.4, 2)); };
  auto accel = [](double, double v) { return BoundedProfile::Accelerations{0.8 - 0.5 * v, 0.6}; };
  const BoundedProfile b(5.0, 0.0, 0.01, v_max, accel);
  EXPECT_TRUE(b.withinLimits());
  const auto& s = b.sampleLengths();
  const auto& v = b.sampleSpeeds();
  ASSERT_EQ(s.size(), 501u);
  EXPECT_EQ(v.front(), 0.0);
  EXPECT_EQ(v.back(), 0.0);
  for (size_t i = 0; i < s.size(); ++i) EXPECT_LE(v[i], v_max(s[i]) + 1e-12) << i;
  EXPECT_NEAR(v[250], 0.3, 1e-3);  // the dip is where the speed is decided
  // Between samples: s' = v, the speed within the larger limit of its step's ends (first order
  // in the step), the acceleration within what the step's start allows at its speed (the
  // step's).
  const double dt = 1e-3;
  double prev_v = 0.0;
  int dips = 0;
  for (double t = dt; t < b.duration(); t += dt) {
    const double x = b.s(t), w = b.v(t);
    ASSERT_LE(w, v_max(x) + 0.01) << t;
    ASSERT_GE(x, b.s(t - dt)) << t;
    ASSERT_NEAR((x - b.s(t - dt)) / dt, 0.5 * (w + prev_v), 1e-3) << t;
    const double a = (w - prev_v) / dt;
    const size_t i = std::upper_bound(s.begin(), s.end(), b.s(t - dt)) - s.begin() - 1;
    ASSERT_LE(a, accel(s[i], v[i]).accel + 1e-6) << t;
    ASSERT_GE(a, -0.6 - 1e-6) << t;
    if (w < 0.31 && x > 2.0 && x < 3.0) ++dips;
    prev_v = w;
  }
  EXPECT_GT(dips, 0);
  EXPECT_NEAR(b.s(b.duration()), 5.0, 1e-12);
  // Faster everywhere than the trapezoid under the least of the limits, slower than under the
  // largest.
  EXPECT_GT(b.duration(), TrapezoidalProfile(5.0, 0.0, 1.0, 0.8).duration());
  EXPECT_LT(b.duration(), TrapezoidalProfile(5.0, 0.0, 0.3, 0.3).duration());
}

TEST(BoundedProfile, FlagsWhatItCannotKeepAndRejectsBadInput) {
  // 1 m/s with 0.1 m to stop at 0.5 m/s^2 needs 1 m: it brakes harder, and ends at rest.
  const BoundedProfile fast = constantLimits(0.1, 1.0, 0.02, 1.0, 0.5);
  EXPECT_FALSE(fast.withinLimits());
  EXPECT_NEAR(fast.s(fast.duration()), 0.1, 1e-12);
  EXPECT_EQ(fast.v(fast.duration()), 0.0);
  // From above a point's limit: down to it at once.
  const BoundedProfile above = constantLimits(5.0, 1.5, 0.02, 1.0, 0.5);
  EXPECT_FALSE(above.withinLimits());
  EXPECT_LE(above.v(0.03), 1.0 + 1e-12);
  const BoundedProfile none = constantLimits(0.0, 0.0, 0.02, 1.0, 0.5);
  EXPECT_EQ(none.duration(), 0.0);
  EXPECT_EQ(none.s(1.0), 0.0);
  EXPECT_THROW(constantLimits(-1.0, 0.0, 0.02, 1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(constantLimits(1.0, 0.0, 0.0, 1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(constantLimits(1.0, std::nan(""), 0.02, 1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(constantLimits(1.0, 0.0, 0.02, 0.0, 0.5), std::invalid_argument);
  EXPECT_THROW(constantLimits(1.0, 0.0, 0.02, 1.0, INFINITY), std::invalid_argument);
}

}  // namespace
}  // namespace odd
