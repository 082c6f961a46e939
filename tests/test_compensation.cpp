// Compensation (section 4.2): eq. 22, eq. 25 with its k = 2 (eqs. 23/24) and k = 1 cases, the
// compensation region, and the defined edge cases.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/params.h"
#include "offset_diff_drive/regions.h"
#include "test_fixtures.h"

namespace odd {
namespace {

constexpr double kD1 = 0.25;  // [m]

CompensationSettings on(double gain = 2.0) {
  CompensationSettings s;
  s.enabled = true;
  s.gain = gain;
  return s;
}

TEST(GammaGoal, StraightPathIsPurePull) {
  const GammaGoal g = gammaGoal(kD1, 0.0, 1.0);
  EXPECT_NEAR(std::abs(g.value), kPi, 1e-15);
  EXPECT_FALSE(g.saturated);
}

TEST(GammaGoal, ChassisTurnsWithThePath) {
  for (double omega : {-2.0, -0.4, 0.3, 1.5}) {
    const double c = 1.2;
    const GammaGoal g = gammaGoal(kD1, omega, c);
    EXPECT_LT(std::cos(g.value), 0.0);                            // in pull
    EXPECT_NEAR(chassisTurnRate(kD1, c, g.value), omega, 1e-12);  // theta_c_dot = omega
  }
}

TEST(GammaGoal, TurnTighterThanD1SaturatesAtNeutralSteering) {
  const GammaGoal left = gammaGoal(kD1, 10.0, 1.0);  // |d1 omega / c| = 2.5
  EXPECT_TRUE(left.saturated);
  EXPECT_DOUBLE_EQ(left.value, kPi / 2);
  const GammaGoal right = gammaGoal(kD1, -10.0, 1.0);
  EXPECT_TRUE(right.saturated);
  EXPECT_DOUBLE_EQ(right.value, -kPi / 2);
  EXPECT_FALSE(gammaGoal(kD1, 4.0, 1.0).saturated);  // exactly d1: the limit itself
}

TEST(GammaGoal, RejectsZeroSpeedAndNan) {
  EXPECT_THROW(gammaGoal(kD1, 0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(gammaGoal(kD1, std::nan(""), 1.0), std::invalid_argument);
  EXPECT_THROW(gammaGoal(kD1, 0.1, std::nan("")), std::invalid_argument);
}

// Eq. 23 written out: mirror about the axis at theta_c + gamma_goal.
Vec2 mirrorEq23(double theta_c, double gamma_goal, const Vec2& v) {
  const double a = theta_c + gamma_goal;
  Eigen::Matrix2d rot;
  rot << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return rot * Eigen::Vector2d(1, -1).asDiagonal() * rot.transpose() * v;
}

TEST(Compensation, GainTwoIsTheMirrorOfEq23) {
  test::RandomStates rnd(21);
  for (int i = 0; i < 200; ++i) {
    const double tc = rnd.uniform(-4, 4), omega = rnd.uniform(-1, 1);
    const Vec2 v = 1.3 * unit(tc + kPi + rnd.uniform(-1.4, 1.4));  // pull inputs
    const Compensated r = compensate(on(), kD1, tc, v, omega);
    ASSERT_EQ(r.status, CompensationStatus::kApplied);
    EXPECT_LT((r.v - mirrorEq23(tc, r.gamma_goal, v)).norm(), 1e-12);
    EXPECT_NEAR(r.v.norm(), v.norm(), 1e-12);  // magnitude kept
    EXPECT_NEAR(wrapAngle(r.gamma_out - *velocityAngle(tc, r.v)), 0.0, 1e-12);
  }
}

TEST(Compensation, GainOneSendsTheVelocityAlongGammaGoal) {
  const double tc = 0.7, omega = 0.5;
  const Vec2 v = 1.0 * unit(tc + kPi - 0.4);
  const Compensated r = compensate(on(1.0), kD1, tc, v, omega);
  EXPECT_NEAR(*velocityAngle(tc, r.v), r.gamma_goal, 1e-12);
  // The chassis then turns with the path: the drift is stopped, not reversed.
  EXPECT_NEAR(chassisTurnRate(kD1, v.norm(), *velocityAngle(tc, r.v)), omega, 1e-12);
}

TEST(Compensation, ErrorIsWrappedAcrossPlusMinusPi) {
  // Chassis at 179 deg, input along +x: gamma = -179 deg, goal 180 deg: the error is +1 deg.
  const double tc = deg2rad(179.0);
  const Compensated r = compensate(on(), kD1, tc, Vec2(1, 0), 0.0);
  EXPECT_NEAR(r.gamma_in, deg2rad(-179.0), 1e-12);
  EXPECT_NEAR(r.gamma_err, deg2rad(1.0), 1e-12);
  EXPECT_NEAR(std::atan2(r.v.y(), r.v.x()), deg2rad(-2.0), 1e-12);  // rotated by -2 deg only
  const Compensated l = compensate(on(), kD1, -tc, Vec2(1, 0), 0.0);
  EXPECT_NEAR(l.gamma_err, deg2rad(-1.0), 1e-12);
}

TEST(Compensation, StoppedDisabledAndOutsideRegionPassUnchanged) {
  const Vec2 tiny(1e-8, 0);
  const Compensated s = compensate(on(), kD1, 0.0, tiny, 0.3);
  EXPECT_EQ(s.status, CompensationStatus::kStopped);
  EXPECT_TRUE(s.v == tiny);
  EXPECT_TRUE(std::isfinite(s.gamma_goal));

  const Vec2 v = unit(kPi - 0.3);
  CompensationSettings off = on();
  off.enabled = false;
  EXPECT_EQ(compensate(off, kD1, 0.0, v, 0.0).status, CompensationStatus::kDisabled);
  EXPECT_TRUE(compensate(off, kD1, 0.0, v, 0.0).v == v);

  const Vec2 push = unit(0.3);  // push input, outside the default (pull) region
  const Compensated o = compensate(on(), kD1, 0.0, push, 0.0);
  EXPECT_EQ(o.status, CompensationStatus::kOutsideRegion);
  EXPECT_TRUE(o.v == push);
}

TEST(Compensation, TurnTooTightIsReportedAndFinite) {
  const Compensated r = compensate(on(), kD1, 0.0, Vec2(-0.1, 0.0), 3.0);  // d1 omega / c = 7.5
  EXPECT_EQ(r.status, CompensationStatus::kTurnTooTight);
  EXPECT_TRUE(r.v.allFinite());
  EXPECT_TRUE(r.applied());
}

TEST(Compensation, NonFiniteInputThrows) {
  EXPECT_THROW(compensate(on(), kD1, 0.0, Vec2(std::nan(""), 0), 0.0), std::invalid_argument);
  EXPECT_THROW(compensate(on(), kD1, std::nan(""), Vec2(1, 0), 0.0), std::invalid_argument);
  EXPECT_THROW(compensate(on(), kD1, 0.0, Vec2(1, 0), INFINITY), std::invalid_argument);
}

TEST(CompensationRegion, DependsOnSpeedAndMayReachIntoPush) {
  CompensationBand slow{0.0, 0.5, deg2rad(-120), deg2rad(120)};  // wide, into push
  CompensationBand fast{0.5, INFINITY, deg2rad(-30), deg2rad(30)};
  const CompensationRegion r({slow, fast});
  const double off45 = kPi + deg2rad(45), off100 = kPi + deg2rad(100);
  EXPECT_TRUE(r.contains(off45, 0.2));
  EXPECT_FALSE(r.contains(off45, 1.0));
  EXPECT_TRUE(r.contains(off100, 0.2));  // a push direction (cos > 0), inside the slow band
  EXPECT_LT(std::cos(off100), 0.2);
  EXPECT_TRUE(r.contains(kPi, 1.0));
  EXPECT_FALSE(r.contains(kPi, -1.0));
}

TEST(CompensationRegion, RejectsBadBands) {
  EXPECT_THROW(CompensationRegion(std::vector<CompensationBand>{}), config::Error);
  EXPECT_THROW(CompensationRegion({{1.0, 0.5, -1, 1}}), config::Error);           // speed order
  EXPECT_THROW(CompensationRegion({{0.0, 1.0, 1.0, -1.0}}), config::Error);       // offset order
  EXPECT_THROW(CompensationRegion({{0.0, 1.0, -4.0, 1.0}}), config::Error);       // beyond -pi
  EXPECT_THROW(CompensationRegion({{std::nan(""), 1.0, -1, 1}}), config::Error);  // NaN
}

// The hysteresis: entering needs the band itself; once applied, the correction holds within the
// hysteresis outside the band's edges and drops beyond them; without being applied before, the
// widened edge does not count. Settings outside [0, 90] deg are refused.
TEST(CompensationRegion, HysteresisHoldsTheCorrectionPastTheEdgeOnceApplied) {
  CompensationSettings s = on();
  s.region = CompensationRegion(
      {{0.0, std::numeric_limits<double>::infinity(), -deg2rad(25.0), deg2rad(25.0)}});
  s.hysteresis = deg2rad(10.0);
  const double tc = 0.0;  // pure pull is along -x
  auto at = [](double offset_deg) -> Vec2 { return -unit(deg2rad(offset_deg)); };  // from pull
  EXPECT_TRUE(compensate(s, kD1, tc, at(20.0), 0.0, false).applied());
  EXPECT_FALSE(compensate(s, kD1, tc, at(30.0), 0.0, false).applied());  // outside, not held
  EXPECT_TRUE(compensate(s, kD1, tc, at(30.0), 0.0, true).applied());    // held past the edge
  EXPECT_TRUE(compensate(s, kD1, tc, at(-34.9), 0.0, true).applied());   // on either side
  const Compensated out = compensate(s, kD1, tc, at(35.1), 0.0, true);
  EXPECT_EQ(out.status, CompensationStatus::kOutsideRegion);  // beyond the hysteresis
  // The correction held past the edge is eq. 25 itself.
  const Compensated held = compensate(s, kD1, tc, at(30.0), 0.0, true);
  EXPECT_NEAR(wrapAngle(held.gamma_out - (held.gamma_in - 2.0 * held.gamma_err)), 0.0, 1e-12);
  s.hysteresis = 0.0;
  EXPECT_FALSE(compensate(s, kD1, tc, at(30.0), 0.0, true).applied());
  for (const double bad : {-0.1, kPi / 2 + 0.01, std::nan("")}) {
    s.hysteresis = bad;
    EXPECT_THROW(s.validate(), config::Error) << bad;
  }
}

// Closed loop on the kinematic model: k = 0 diverges, k = 1 holds the error, k = 2 removes it.
double finalError(double gain, double err0) {
  const RobotParams p = test::otbot1();
  Configuration c = Configuration::fromPose(0, 0, 0, kPi + err0, -kPi / 2);
  CompensationSettings s = on(gain);
  s.enabled = gain > 0.0;
  for (int i = 0; i < 2000; ++i) {  // 2 m at 1 m/s
    const Compensated r = compensate(s, p.d1, c.thetaC(), Vec2(1, 0), 0.0);
    c = stepAxes(p, c, axesFromTwist(p, c.thetaC(), Vector3(r.v.x(), r.v.y(), 0)), 1e-3);
  }
  return wrapAngle(*velocityAngle(c.thetaC(), Vec2(1, 0)) - kPi);
}

TEST(Compensation, GainZeroDivergesOneHoldsTwoReturns) {
  const double err0 = deg2rad(5.0);
  EXPECT_GT(std::abs(finalError(0.0, err0)), deg2rad(90.0));
  EXPECT_NEAR(std::abs(finalError(1.0, err0)), err0, deg2rad(0.01));
  EXPECT_LT(std::abs(finalError(2.0, err0)), deg2rad(0.01));
}

}  // namespace
}  // namespace odd
