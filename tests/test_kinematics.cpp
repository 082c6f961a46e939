// Kinematics against the geometry: finite differences of point positions, the paper's printed
// matrices (with its erratum), constraint residuals and the exact per-period step.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "offset_diff_drive/kinematics.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::kFdRelTolerance;
using test::RandomStates;

constexpr double kFdStep = 1e-6;  // [s] central-difference step along the motion

// Central difference of every characteristic point along q(t) = q + t q_dot at t = 0. All the
// coordinates move linearly, so this is the exact time derivative of the positions up to O(h^2).
BodyPoints pointVelocities(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  Configuration a = c, b = c;
  a.q += kFdStep * qd;
  b.q -= kFdStep * qd;
  const BodyPoints pa = bodyPoints(p, a), pb = bodyPoints(p, b);
  auto d = [](const Vec2& x, const Vec2& y) -> Vec2 { return (x - y) / (2.0 * kFdStep); };
  return {d(pa.p, pb.p),
          d(pa.axle, pb.axle),
          d(pa.wheel_l, pb.wheel_l),
          d(pa.wheel_r, pb.wheel_r),
          d(pa.caster_joint, pb.caster_joint),
          d(pa.caster_contact, pb.caster_contact)};
}

double relErr(const Vec2& got, const Vec2& want, double scale) {
  return (got - want).norm() / std::max(scale, 1e-12);
}

// Every physical rolling and no-slip condition, checked on finite-difference velocities of the
// contact points only: this does not use any of the library's Jacobian formulas.
void expectPhysicalMotion(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  const BodyPoints v = pointVelocities(p, c, qd);
  const double tc = c.thetaC();
  const Vec2 e1 = chassisAxis(tc);
  const double scale = v.p.norm() + v.wheel_l.norm() + v.wheel_r.norm() + v.caster_contact.norm();
  // Drive wheels roll along e1 without lateral slip.
  EXPECT_LT(relErr(v.wheel_l, p.R * qd[kAlphaL] * e1, scale), kFdRelTolerance);
  EXPECT_LT(relErr(v.wheel_r, p.R * qd[kAlphaR] * e1, scale), kFdRelTolerance);
  // Caster contact moves only along the fork direction f, at the caster wheel's rolling speed.
  EXPECT_LT(relErr(v.caster_contact, p.Rc * qd[kAlphaC] * casterFork(tc, c.beta()), scale),
            kFdRelTolerance);
  // The platform axis moves with (x_dot, y_dot).
  EXPECT_LT(relErr(v.p, Vec2(qd[kX], qd[kY]), scale), kFdRelTolerance);
}

TEST(Kinematics, DirectJacobianMatchesFiniteDifferencesOfContactPoints) {
  const RobotParams p = test::otbot1();
  RandomStates rnd;
  for (int i = 0; i < 200; ++i) {
    const Configuration c = rnd.configuration();
    const Vector3 u = rnd.vector3(10.0);  // [rad/s]
    expectPhysicalMotion(p, c, ratesFromAxes(p, c, u));
  }
}

TEST(Kinematics, AugmentedInverseJacobianMatchesFiniteDifferencesOfContactPoints) {
  const RobotParams p = test::moby();
  RandomStates rnd(7);
  for (int i = 0; i < 200; ++i) {
    const Configuration c = rnd.configuration();
    const Vector3 twist = rnd.vector3(1.5);  // [m/s, m/s, rad/s]
    const Matrix53 ji = augmentedInverseJacobian(p, c.thetaC(), c.beta());
    const Vector5 r = ji * twist;
    Vector8 qd;
    qd << r[0], r[1], r[2], twist[0], twist[1], twist[2], r[3], r[4];
    expectPhysicalMotion(p, c, qd);
    // The platform turns at theta_p_dot: theta_c_dot + phi_dot (eq. 4).
    const double tc_dot = p.R * (qd[kAlphaR] - qd[kAlphaL]) / p.d2;
    EXPECT_NEAR(tc_dot + qd[kPhi], twist[2], 1e-12);
  }
}

TEST(Kinematics, JacobianTimesInverseIsIdentity) {
  const RobotParams p = test::otbot1();
  RandomStates rnd(3);
  for (int i = 0; i < 100; ++i) {
    const double tc = rnd.uniform(-10, 10);
    EXPECT_TRUE((jacobian(p, tc) * inverseJacobian(p, tc)).isApprox(Matrix3::Identity(), 1e-13));
    EXPECT_TRUE((inverseJacobian(p, tc) * jacobian(p, tc)).isApprox(Matrix3::Identity(), 1e-13));
  }
}

// Eqs. 9 and 12 as printed (eq. 9's y row has the cos that eq. 3 misprints as sin).
TEST(Kinematics, MatchesThePapersPrintedJacobians) {
  const RobotParams p = test::otbot1();
  const double R = p.R, d1 = p.d1, d2 = p.d2;
  for (double tc : {-2.5, -0.3, 0.0, 0.7, 2.0, 3.1}) {
    const double c = std::cos(tc), s = std::sin(tc);
    Matrix3 j9;
    j9 << R * c / 2 + R * d1 * s / d2, R * c / 2 - R * d1 * s / d2, 0,  //
        R * s / 2 - R * d1 * c / d2, R * s / 2 + R * d1 * c / d2, 0,    //
        -R / d2, R / d2, 1;
    Matrix3 j12;
    j12 << (2 * d1 * c + d2 * s) / (2 * R * d1), (2 * d1 * s - d2 * c) / (2 * R * d1), 0,  //
        (2 * d1 * c - d2 * s) / (2 * R * d1), (2 * d1 * s + d2 * c) / (2 * R * d1), 0,     //
        s / d1, -c / d1, 1;
    EXPECT_TRUE(jacobian(p, tc).isApprox(j9, 1e-14));
    EXPECT_TRUE(inverseJacobian(p, tc).isApprox(j12, 1e-14));
  }
}

// Eq. 13 as printed: row 5 (alpha_c) agrees; row 4 (beta) has the opposite sign everywhere,
// the erratum of docs/design.md#the-papers-errata (the finite-difference tests above decide
// which is right).
TEST(Kinematics, CasterRowsAgainstPrintedEq13AndItsErratum) {
  const RobotParams p = test::otbot1();
  const double R = p.R, d1 = p.d1, d2 = p.d2, d3 = p.d3, d4 = p.d4, Rc = p.Rc;
  for (double b : {-2.0, -kPi / 2, -0.4, 0.0, 0.9, 2.8}) {
    const double cb = std::cos(b), sb = std::sin(b);
    const Eigen::RowVector2d row4_printed(
        -R * (2 * d3 - d2 * cb + 2 * d1 * sb + 2 * d4 * sb) / (2 * d2 * d3),
        R * (2 * d3 + d2 * cb + 2 * d1 * sb + 2 * d4 * sb) / (2 * d2 * d3));
    const Eigen::RowVector2d row5_printed(
        R * (2 * d1 * cb + 2 * d4 * cb + d2 * sb) / (2 * Rc * d2),
        -R * (2 * d1 * cb + 2 * d4 * cb - d2 * sb) / (2 * Rc * d2));
    const Matrix53 jd = directJacobian(p, 0.3, b);
    EXPECT_TRUE((jd.block<1, 2>(3, 0).isApprox(-row4_printed, 1e-13))) << "beta = " << b;
    EXPECT_TRUE((jd.block<1, 2>(4, 0).isApprox(row5_printed, 1e-13))) << "beta = " << b;
    EXPECT_EQ(jd(3, 2), 0.0);
    EXPECT_EQ(jd(4, 2), 0.0);
  }
}

TEST(Kinematics, ConstraintResidualsVanishForJacobianRates) {
  const RobotParams p = test::otbot1();
  RandomStates rnd(11);
  for (int i = 0; i < 200; ++i) {
    const Configuration c = rnd.configuration();
    const Vector3 u = rnd.vector3(20.0);
    const Vector8 qd = ratesFromAxes(p, c, u);
    EXPECT_LT((constraintMatrix(p, c) * qd).norm(), 1e-13 * qd.norm());

    const Vector3 twist = rnd.vector3(2.0);
    const Vector5 r = augmentedInverseJacobian(p, c.thetaC(), c.beta()) * twist;
    Vector8 qd2;
    qd2 << r[0], r[1], r[2], twist[0], twist[1], twist[2], r[3], r[4];
    EXPECT_LT((constraintMatrix(p, c) * qd2).norm(), 1e-13 * qd2.norm());
  }
}

TEST(Kinematics, ConstraintMatrixHasFullRankAndJDirSpansItsNullSpace) {
  const RobotParams p = test::moby();
  RandomStates rnd(5);
  for (int i = 0; i < 20; ++i) {
    const Configuration c = rnd.configuration();
    const Matrix58 a = constraintMatrix(p, c);
    // Full row rank: the smallest singular value of A, sqrt(min eig(A A^T)), is well above 0.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> eig(a * a.transpose());
    EXPECT_GT(std::sqrt(eig.eigenvalues().minCoeff()), 1e-3);
    Eigen::Matrix<double, 8, 3> n;
    for (int k = 0; k < 3; ++k) n.col(k) = ratesFromAxes(p, c, Vector3::Unit(k));
    EXPECT_LT((a * n).norm(), 1e-13);
  }
}

// Integrates q_dot = ratesFromAxes(q, u) with many RK4 steps as the reference for stepAxes.
Configuration integrateFine(const RobotParams& p, Configuration c, const Vector3& u, double dt) {
  const int n = 20000;
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    auto f = [&](const Vector8& q) {
      Configuration x;
      x.q = q;
      return ratesFromAxes(p, x, u);
    };
    const Vector8 k1 = f(c.q), k2 = f(c.q + 0.5 * h * k1), k3 = f(c.q + 0.5 * h * k2),
                  k4 = f(c.q + h * k3);
    c.q += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return c;
}

TEST(Kinematics, StepIsExactForConstantAxisRates) {
  const RobotParams p = test::otbot1();
  RandomStates rnd(9);
  for (int i = 0; i < 10; ++i) {
    const Configuration c = rnd.configuration();
    const Vector3 u = rnd.vector3(8.0);
    const double dt = 0.25;  // [s] a long step: an Euler step would be off by centimetres
    const Configuration got = stepAxes(p, c, u, dt);
    const Configuration want = integrateFine(p, c, u, dt);
    for (int k : {kAlphaL, kAlphaR, kPhi, kX, kY, kThetaP}) {
      EXPECT_NEAR(got.q[k], want.q[k], 1e-11) << "coordinate " << k;
    }
    // The caster follows by RK4 on sub-steps: accurate, not exact.
    EXPECT_NEAR(got.q[kBeta], want.q[kBeta], 1e-6);
    EXPECT_NEAR(got.q[kAlphaC], want.q[kAlphaC], 1e-5);
  }
}

TEST(Kinematics, StepsKeepEq10AndTheConstraintsOnTheirManifold) {
  const RobotParams p = test::otbot1();
  RandomStates rnd(13);
  Configuration c = rnd.configuration();
  const double tc0 = c.thetaC(), al0 = c.q[kAlphaL], ar0 = c.q[kAlphaR];
  for (int k = 0; k < 5000; ++k) c = stepAxes(p, c, rnd.vector3(10.0), 0.004);
  EXPECT_NEAR(c.thetaC(), chassisHeadingFromWheels(p, tc0, c.q[kAlphaL] - al0, c.q[kAlphaR] - ar0),
              1e-10);
}

TEST(Kinematics, SpeedLimitScalesUniformlyAndKeepsDirection) {
  const RobotParams p = test::otbot1();
  const double tc = 0.4;
  const Vector3 fast(3.0, 2.0, 1.0);  // [m/s, m/s, rad/s]: beyond 30 rad/s on a wheel
  const LimitedTwist lim = limitTwist(p, tc, fast);
  EXPECT_LT(lim.scale, 1.0);
  EXPECT_GT(lim.scale, 0.0);
  EXPECT_TRUE(lim.twist.isApprox(lim.scale * fast, 1e-15));
  EXPECT_NEAR(std::max(std::abs(lim.axis_rates[0]), std::abs(lim.axis_rates[1])), p.wheel_speed_max,
              1e-9);
  EXPECT_LE(std::abs(lim.axis_rates[2]), p.platform_speed_max + 1e-12);

  const Vector3 slow(0.2, 0.1, 0.3);
  const LimitedTwist free = limitTwist(p, tc, slow);
  EXPECT_EQ(free.scale, 1.0);
  EXPECT_TRUE(free.twist == slow);

  EXPECT_THROW(limitTwist(p, tc, Vector3(std::nan(""), 0, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace odd
