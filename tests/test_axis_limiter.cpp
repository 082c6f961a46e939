// The direction-keeping limits of the axes' acceleration and jerk (src/drive/axis_limiter.cpp):
// a command within them passes, a step, a stop and a braking to a slower command keep the
// direction, a turn faster than the axes converges, and over random commands and states (a
// property test) no limit is ever exceeded and the axis ratios are kept to 1e-9.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "offset_diff_drive/drive/axis_limiter.h"
#include "test_fixtures.h"

namespace odd::drive {
namespace {

constexpr double kPeriod = 0.004;         // [s]
constexpr double kRatioTolerance = 1e-9;  // [-]

TEST(AxisLimiter, WithinTheLimitsTheCommandPassesUnchanged) {
  const Vector3 accel(20, 20, 10);
  const AccelLimited r =
      limitAxisAcceleration(Vector3(1.0, 1.05, 0.5), Vector3(0.95, 1.0, 0.48), accel, kPeriod);
  EXPECT_FALSE(r.limited);
  EXPECT_EQ(r.rates, Vector3(1.0, 1.05, 0.5));
}

TEST(AxisLimiter, ALargeStepIsScaledKeepingTheDirection) {
  const Vector3 accel(20, 20, 10), desired(10.0, -8.0, 2.0);
  Vector3 prev = Vector3::Zero();
  int steps = 0;
  while (prev != desired) {
    const AccelLimited r = limitAxisAcceleration(desired, prev, accel, kPeriod);
    ASSERT_TRUE(r.direction_kept);
    if (r.rates.norm() > 0) {
      ASSERT_LT(test::ratioError(r.rates, desired), kRatioTolerance) << steps;
    }
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all());
    prev = r.rates;
    ASSERT_LT(++steps, 1000);
  }
  EXPECT_EQ(steps, 125);  // the fastest axis, 10 rad/s at 20 rad/s^2
}

TEST(AxisLimiter, AZeroCommandIsTheRampThatKeepsTheDirection) {
  const Vector3 accel(20, 20, 10), start(6.0, 4.0, -1.5);
  Vector3 prev = start;
  int steps = 0;
  while (prev.norm() > 0.0) {
    const AccelLimited r = limitAxisAcceleration(Vector3::Zero(), prev, accel, kPeriod);
    ASSERT_TRUE(r.direction_kept);
    if (r.rates.norm() > 0) {
      ASSERT_LT(test::ratioError(r.rates, start), kRatioTolerance) << steps;
    }
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all());
    prev = r.rates;
    ASSERT_LT(++steps, 1000);
  }
  // The platform's 1.5 rad/s at 10 rad/s^2 would take 0.15 s; the wheels' 6 at 20 take 0.3 s:
  // the slowest to stop sets the common pace.
  EXPECT_EQ(steps, 75);
}

TEST(AxisLimiter, BrakingToASlowerCommandKeepsTheDirection) {
  const Vector3 accel(20, 20, 10), desired(1.0, 0.8, 0.1);
  Vector3 prev = 10.0 * desired;
  int steps = 0;
  while (prev != desired) {
    const AccelLimited r = limitAxisAcceleration(desired, prev, accel, kPeriod);
    ASSERT_TRUE(r.direction_kept) << steps;
    ASSERT_GE(r.scale, 1.0);  // still above the command while braking to it
    ASSERT_LT(test::ratioError(r.rates, desired), kRatioTolerance);
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all());
    prev = r.rates;
    ASSERT_LT(++steps, 1000);
  }
  EXPECT_EQ(steps, 113);  // from 10 to 1 rad/s at 20 rad/s^2
}

TEST(AxisLimiter, ATurnFasterThanTheAxesConvergesWithinTheLimits) {
  const Vector3 accel(20, 20, 10), desired(-3.0, 3.0, 1.0);
  Vector3 prev(3.0, 3.0, 0.0);
  bool turned = false;
  for (int k = 0; k < 500; ++k) {
    const AccelLimited r = limitAxisAcceleration(desired, prev, accel, kPeriod);
    turned = turned || !r.direction_kept;
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all()) << k;
    prev = r.rates;
  }
  EXPECT_TRUE(turned);
  EXPECT_LT((prev - desired).norm(), 1e-9);
  EXPECT_THROW(limitAxisAcceleration(desired, prev, Vector3(0, 1, 1), kPeriod),
               std::invalid_argument);
}

// The limits of acceleration and jerk, of the axes and of the body twist, over random commands
// and states: never exceeded (the jerk only where jerk_relaxed does not say so), and the axis
// ratios of the command kept to 1e-9 whenever the factor could be used.
TEST(RateLimiter, NoLimitIsEverExceededAndTheDirectionIsKept) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-20.0, 20.0), pick(0.0, 1.0);
  const RobotParams p = test::otbot1();
  int kept = 0, relaxed = 0, fallbacks = 0;
  for (int run = 0; run < 300; ++run) {
    RateLimits l = axisLimits(Vector3(20, 20, 10), Vector3(400, 400, 200));
    const Matrix3 J = jacobian(p, u(gen));
    for (int i = 0; i < 3; ++i) {
      RateRow r;
      r.c = J.row(i).transpose();
      r.accel = i < 2 ? 1.0 : 2.0;
      r.jerk = i < 2 ? 20.0 : 40.0;
      r.accel_bound = Bound::kBodyAccel;
      r.jerk_bound = Bound::kBodyJerk;
      l.add(r);
    }
    Vector3 accel = Vector3::Zero(), prev = Vector3::Zero();
    Vector3 desired(u(gen), u(gen), 0.3 * u(gen));
    for (int k = 0; k < 400; ++k) {
      if (pick(gen) < 0.02) desired = Vector3(u(gen), u(gen), 0.3 * u(gen));
      if (pick(gen) < 0.01) desired = Vector3::Zero();
      // Periods of different lengths, as drive_node steps on feedback and on each cmd_vel.
      const double dt = pick(gen) < 0.3 ? 0.1 * kPeriod : kPeriod;
      const AccelLimited r = limitRates(desired, prev, accel, l, dt);
      for (int i = 0; i < l.count; ++i) {
        const RateRow& row = l.rows[static_cast<std::size_t>(i)];
        const double change = row.c.dot(r.rates - prev);
        ASSERT_LE(std::abs(change), row.accel * dt * (1 + 1e-9) + 1e-12) << run << " " << k;
        if (!r.jerk_relaxed) {
          ASSERT_LE(std::abs(change - row.c.dot(accel) * dt),
                    row.jerk * dt * dt * (1 + 1e-9) + 1e-12)
              << run << " " << k;
        }
      }
      if (r.limited && r.direction_kept && desired.norm() > 0 && r.rates.norm() > 0) {
        ASSERT_LT(test::ratioError(r.rates, desired), kRatioTolerance) << run << " " << k;
        ++kept;
      }
      relaxed += r.jerk_relaxed;
      fallbacks += !r.direction_kept;
      accel = (r.rates - prev) / dt;
      prev = r.rates;
    }
  }
  std::printf(
      "rate limiter: %d limited periods with the direction kept, %d with the jerk "
      "relaxed, %d turning\n",
      kept, relaxed, fallbacks);
  EXPECT_GT(kept, 10000);
}

// diff_drive_controller's jerk test, on the axes: from rest towards a step the acceleration
// rises at the jerk limit, the speed as J t^2 / 2, until the acceleration limit.
TEST(RateLimiter, AJerkLimitRampsTheAccelerationUp) {
  const RateLimits l = axisLimits(Vector3(20, 20, 10), Vector3(100, 100, 100));
  Vector3 accel = Vector3::Zero(), prev = Vector3::Zero();
  const Vector3 desired(10.0, 10.0, 0.0);
  for (int k = 1; k <= 50; ++k) {
    const AccelLimited r = limitRates(desired, prev, accel, l, kPeriod);
    const double t = k * kPeriod;
    if (t < 0.19) {  // 100 rad/s^3 reaches 20 rad/s^2 at 0.2 s
      EXPECT_NEAR(r.rates[0], 100.0 * t * (t + kPeriod) / 2.0, 1e-9) << k;  // the discrete J t^2/2
      EXPECT_EQ(r.acting, Bound::kAxisJerk) << k;
    }
    accel = (r.rates - prev) / kPeriod;
    prev = r.rates;
  }
}

}  // namespace
}  // namespace odd::drive
