// Regions and the passive dynamics of section 4 and 8.1: the chassis converges to pure push and
// diverges from pure pull at the rate of eq. 20; the caster trails in push and leaves
// beta = -pi/2 in pull; eq. 21's turn radius does not depend on the speed.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/regions.h"
#include "test_fixtures.h"

namespace odd {
namespace {

constexpr double kDt = 1e-3;  // [s] command period of these runs

// Drives p with a world-fixed velocity v (and no platform rotation) for `steps` periods.
Configuration drive(const RobotParams& p, Configuration c, const Vec2& v, int steps,
                    double dt = kDt) {
  for (int i = 0; i < steps; ++i) {
    c = stepAxes(p, c, axesFromTwist(p, c.thetaC(), Vector3(v.x(), v.y(), 0.0)), dt);
  }
  return c;
}

// gamma of a world-fixed velocity along +x for a chassis at theta_c.
double gammaOf(double theta_c) {
  return *velocityAngle(theta_c, Vec2(1, 0));
}

TEST(Regions, ClassifiesWithTolerance) {
  EXPECT_EQ(classify(0.0), Region::kPush);
  EXPECT_EQ(classify(kPi), Region::kPull);
  EXPECT_EQ(classify(-kPi + 0.1), Region::kPull);
  EXPECT_EQ(classify(kPi / 2), Region::kNeutral);
  EXPECT_EQ(classify(kPi / 2 - 0.01, 0.1), Region::kNeutral);
  EXPECT_EQ(classify(kPi / 2 - 0.2, 0.1), Region::kPush);
  EXPECT_THROW(classify(0.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(classify(0.0, 1.0), std::invalid_argument);
}

TEST(Regions, VelocityAngleIsRelativeToTheChassisAndUndefinedAtRest) {
  EXPECT_NEAR(*velocityAngle(0.3, unit(0.3 + 2.0)), 2.0, 1e-12);
  EXPECT_NEAR(*velocityAngle(0.0, Vec2(-1, 0)), kPi, 1e-12);  // wrapped to (-pi, pi]
  EXPECT_FALSE(velocityAngle(0.0, Vec2::Zero()).has_value());
  EXPECT_FALSE(velocityAngle(0.0, Vec2(std::nan(""), 0)).has_value());
}

// Eq. 20 integrates to tan(gamma/2) = tan(gamma0/2) exp(-c t / d1).
double gammaExact(double gamma0, double c, double d1, double t) {
  return 2.0 * std::atan(std::tan(gamma0 / 2.0) * std::exp(-c * t / d1));
}

// gamma after driving a world-fixed velocity c along +x for time T from gamma0, at period dt,
// minus eq. 20's exact solution. The held axis rates turn p's velocity within each period, so
// the discrete motion approaches eq. 20 at first order in dt.
double eq20Error(const RobotParams& p, double c, double gamma0, double beta0, double T, double dt) {
  Configuration q = Configuration::fromPose(0, 0, 0, -gamma0, beta0);
  q = drive(p, q, Vec2(c, 0), static_cast<int>(std::lround(T / dt)), dt);
  return wrapAngle(gammaOf(q.thetaC()) - gammaExact(gamma0, c, p.d1, T));
}

TEST(Regions, ChassisConvergesToPushAtTheRateOfEq20) {
  const RobotParams p = test::otbot1();
  const double c = 0.8, gamma0 = 1.2;  // [m/s], [rad]
  for (double T : {0.4, 0.8, 1.6}) {
    const double coarse = eq20Error(p, c, gamma0, -kPi / 2, T, 1e-3);
    const double fine = eq20Error(p, c, gamma0, -kPi / 2, T, 1e-4);
    EXPECT_LT(std::abs(fine), 1e-4) << T;
    EXPECT_NEAR(coarse / fine, 10.0, 0.5) << T;  // first order in dt
  }
  Configuration q = Configuration::fromPose(0, 0, 0, -gamma0, -kPi / 2);
  q = drive(p, q, Vec2(c, 0), 6000);
  EXPECT_NEAR(gammaOf(q.thetaC()), 0.0, 1e-6);  // pure push
}

TEST(Regions, ChassisDivergesFromPullAtTheRateOfEq20) {
  const RobotParams p = test::moby();
  const double c = 0.5, gamma0 = kPi - 0.01;  // 0.57 deg off pure pull
  double prev = gamma0;
  for (double T : {0.25, 0.5, 1.0, 1.5}) {
    const double coarse = eq20Error(p, c, gamma0, kPi / 2, T, 1e-3);
    const double fine = eq20Error(p, c, gamma0, kPi / 2, T, 1e-4);
    // Pull amplifies every error with the deviation itself: bound it relative to that.
    EXPECT_LT(std::abs(fine), 1e-3 * (kPi - gammaExact(gamma0, c, p.d1, T))) << T;
    EXPECT_NEAR(coarse / fine, 10.0, 0.5) << T;
    const double g = gammaExact(gamma0, c, p.d1, T) + fine;
    EXPECT_LT(g, prev);  // leaving pi
    prev = g;
  }
  // The local rate matches eq. 20 as well.
  Configuration q = drive(p, Configuration::fromPose(0, 0, 0, -2.0, kPi / 2), Vec2(c, 0), 1);
  const double g0 = gammaOf(q.thetaC());
  const Configuration q1 = drive(p, q, Vec2(c, 0), 1, 1e-5);
  EXPECT_NEAR((gammaOf(q1.thetaC()) - g0) / 1e-5, gammaRate(p.d1, c, g0), 1e-4);
}

TEST(Regions, TurnRadiusOfEq21IsIndependentOfSpeed) {
  const RobotParams p = test::otbot1();
  const double ds = 1e-3;  // [m] per period at both speeds
  Configuration slow = Configuration::fromPose(0, 0, 0, kPi - 0.05, -kPi / 2);
  Configuration fast = slow;
  for (int i = 0; i < 1500; ++i) {  // 1.5 m
    slow = drive(p, slow, Vec2(0.2, 0), 1, ds / 0.2);
    fast = drive(p, fast, Vec2(2.0, 0), 1, ds / 2.0);
  }
  EXPECT_NEAR(slow.thetaC(), fast.thetaC(), 1e-12);
  EXPECT_NEAR(slow.q[kBeta], fast.q[kBeta], 1e-9);
  // dgamma/ds = 1 / R_turn with R_turn = -d1 / sin(gamma).
  const double g0 = gammaOf(slow.thetaC());
  const Configuration next = drive(p, slow, Vec2(0.2, 0), 1, ds / 0.2);
  EXPECT_NEAR((gammaOf(next.thetaC()) - g0) / ds, 1.0 / turnRadius(p.d1, g0), 1e-3);
  EXPECT_TRUE(std::isinf(turnRadius(p.d1, 0.0)));
}

TEST(Caster, TrailsAtMinusHalfPiInPush) {
  const RobotParams p = test::otbot1();
  // Pure push along +x: chassis axis e1 = +x.
  Configuration q = Configuration::fromPose(0, 0, 0, 0.0, -kPi / 2 + 0.6);
  q = drive(p, q, Vec2(0.5, 0), 4000);  // 2 m
  EXPECT_NEAR(q.q[kBeta], -kPi / 2, 1e-6);
  // The contact K is then behind its joint C.
  const BodyPoints b = bodyPoints(p, q);
  EXPECT_LT(b.caster_contact.x(), b.caster_joint.x());
}

TEST(Caster, LeavesMinusHalfPiWhenPulling) {
  const RobotParams p = test::otbot1();
  // Pure pull along +x: chassis axis e1 = -x; the caster starts 1e-6 rad off -pi/2.
  Configuration q = Configuration::fromPose(0, 0, 0, kPi, -kPi / 2 + 1e-6);
  q = drive(p, q, Vec2(0.5, 0), 1000);  // 0.5 m: about 12 e-foldings over d3
  EXPECT_GT(std::abs(q.q[kBeta] + kPi / 2), 0.1);
  q = drive(p, q, Vec2(0.5, 0), 4000);
  EXPECT_NEAR(wrapAngle(q.q[kBeta]), kPi / 2, 1e-6);  // trailing for the pull direction
  EXPECT_NEAR(wrapAngle(q.thetaC()), kPi, 1e-9);      // the chassis itself stayed in pure pull
}

}  // namespace
}  // namespace odd
