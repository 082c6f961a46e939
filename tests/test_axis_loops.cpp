// The PI velocity loops of the forward model (src/core/axis_loops.cpp): the closed form below
// saturation, the clamp at each motor's limit, anti-windup in both directions, reset.
#include <gtest/gtest.h>

#include "offset_diff_drive/axis_loops.h"

namespace odd {
namespace {

constexpr double kH = 0.004;  // [s] a command period

RobotParams gains() {
  RobotParams p;  // wheel and platform kp 30 N m s/rad, ki 300 N m/rad; limits 40 and 20 N m
  p.platform_kp = 12.0;
  p.platform_ki = 150.0;
  return p;
}

TEST(AxisLoops, BelowTheLimitsTheTorqueIsKpErrorPlusKiTimesTheIntegral) {
  const RobotParams p = gains();
  AxisLoops loops;
  const Vector3 e(0.1, -0.2, 0.05);
  const Vector3 first = loops.torque(p, e, kH);
  const Vector3 second = loops.torque(p, e, kH);
  const Vector3 kp(p.wheel_kp, p.wheel_kp, p.platform_kp);
  const Vector3 ki(p.wheel_ki, p.wheel_ki, p.platform_ki);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(first[i], kp[i] * e[i] + ki[i] * e[i] * kH, 1e-12) << "axis " << i;
    EXPECT_NEAR(second[i], kp[i] * e[i] + ki[i] * 2.0 * e[i] * kH, 1e-12) << "axis " << i;
  }
}

TEST(AxisLoops, EachAxisIsClampedAtItsOwnMotorsLimit) {
  const RobotParams p = gains();
  AxisLoops loops;
  const Vector3 tau = loops.torque(p, Vector3(10.0, -10.0, 10.0), kH);
  EXPECT_DOUBLE_EQ(tau[0], p.wheel_torque_max);
  EXPECT_DOUBLE_EQ(tau[1], -p.wheel_torque_max);
  EXPECT_DOUBLE_EQ(tau[2], p.platform_torque_max);
}

TEST(AxisLoops, SaturatedWithTheErrorTheIntegralDoesNotWindUp) {
  const RobotParams p = gains();
  AxisLoops loops;
  for (int k = 0; k < 1000; ++k) loops.torque(p, Vector3(10.0, 10.0, 10.0), kH);
  // Four seconds at the limit left the integral where it was (zero): a small error of the other
  // sign gets the unsaturated torque at once, not 40 N m for as long as it took to wind up.
  const Vector3 e(-0.1, -0.1, -0.1);
  const Vector3 tau = loops.torque(p, e, kH);
  EXPECT_NEAR(tau[0], p.wheel_kp * e[0] + p.wheel_ki * e[0] * kH, 1e-12);
  EXPECT_NEAR(tau[2], p.platform_kp * e[2] + p.platform_ki * e[2] * kH, 1e-12);
}

TEST(AxisLoops, SaturatedAgainstTheErrorTheIntegralUnwinds) {
  const RobotParams p = gains();
  AxisLoops loops;
  // A small positive error until the integral alone holds the wheel at its limit.
  int steps = 0;
  while (loops.torque(p, Vector3(0.1, 0.0, 0.0), kH)[0] < p.wheel_torque_max) {
    ASSERT_LT(++steps, 100000);
  }
  // Now a negative error: the clamped torque stays at the limit while the integral unwinds,
  // then falls, and never rises again while the error keeps its sign.
  double last = p.wheel_torque_max;
  int at_limit = 0;
  for (int k = 0; k < 400; ++k) {
    const double tau = loops.torque(p, Vector3(-0.01, 0.0, 0.0), kH)[0];
    EXPECT_LE(tau, last + 1e-12) << "step " << k;
    if (tau == p.wheel_torque_max) ++at_limit;
    last = tau;
  }
  EXPECT_LT(last, p.wheel_torque_max);
  EXPECT_LT(at_limit, 400);
}

TEST(AxisLoops, ResetForgetsTheIntegral) {
  const RobotParams p = gains();
  AxisLoops loops;
  for (int k = 0; k < 50; ++k) loops.torque(p, Vector3(0.2, 0.2, 0.2), kH);
  loops.reset();
  const Vector3 tau = loops.torque(p, Vector3(0.1, 0.0, 0.0), kH);
  EXPECT_NEAR(tau[0], p.wheel_kp * 0.1 + p.wheel_ki * 0.1 * kH, 1e-12);
  EXPECT_NEAR(tau[1], 0.0, 1e-15);
  EXPECT_NEAR(tau[2], 0.0, 1e-15);
}

}  // namespace
}  // namespace odd
