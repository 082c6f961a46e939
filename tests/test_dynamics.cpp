// The Lagrangian model checked against the geometry and against physics: kinetic energy from
// finite-difference body velocities, derivatives of M and A, skew-symmetry, power balance,
// inverse/forward consistency, Newton's law for the whole robot, energy conservation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

#include "offset_diff_drive/dynamics.h"
#include "offset_diff_drive/small_lu.h"
#include "offset_diff_drive/stability.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::RandomStates;

constexpr double kFd = 1e-6;         // [s] or [rad] finite-difference step
constexpr double kFdRel = 1e-7;      // [-] finite differences against analytic
constexpr double kRoundRel = 1e-10;  // [-] identities that hold to rounding

RobotParams withPayload() {
  RobotParams p = test::otbot1();
  p.payload_mass = 30.0;  // [kg]
  p.payload_x = 0.12;     // [m]
  p.payload_y = -0.07;
  p.x_g = 0.03;
  return p;
}

// Kinetic energy from the geometry only: every body's CoM position by its definition,
// differentiated numerically along q + t qd, plus each body's yaw and spin rates.
double geometricKineticEnergy(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  auto centres = [&](const Configuration& x) {
    const BodyPoints b = bodyPoints(p, x);
    const Vec2 e1 = chassisAxis(x.thetaC());
    const Vec2 f = casterFork(x.thetaC(), x.beta());
    return std::array<Vec2, 6>{b.p + p.x_g * e1,
                               b.wheel_l,
                               b.wheel_r,
                               b.p + rotate(Vec2(p.payload_x, p.payload_y), x.q[kThetaP]),
                               b.caster_joint + 0.5 * p.d3 * f,
                               b.caster_contact};
  };
  Configuration a = c, b = c;
  a.q += kFd * qd;
  b.q -= kFd * qd;
  const auto pa = centres(a), pb = centres(b);
  const double masses[6] = {p.m_b, p.m_w, p.m_w, p.payload_mass, p.m_cf, p.m_cw};
  double t = 0.5 * p.m_p * Vec2(qd[kX], qd[kY]).squaredNorm();  // platform CoM on the axis
  for (int i = 0; i < 6; ++i) t += 0.5 * masses[i] * ((pa[i] - pb[i]) / (2 * kFd)).squaredNorm();
  const double wc = qd[kThetaP] - qd[kPhi], wf = wc + qd[kBeta], wp = qd[kThetaP];
  t += 0.5 * (p.I_b + 2 * p.I_w_rad) * wc * wc + 0.5 * p.I_p * wp * wp;
  t += 0.5 * (p.I_cf + p.I_cw_rad) * wf * wf;
  t += 0.5 * p.I_w_ax * (qd[kAlphaL] * qd[kAlphaL] + qd[kAlphaR] * qd[kAlphaR]);
  t += 0.5 * p.I_cw_ax * qd[kAlphaC] * qd[kAlphaC];
  return t;
}

Vector8 randomRates(RandomStates& rnd, double scale) {
  Vector8 v;
  for (int i = 0; i < 8; ++i) v[i] = rnd.uniform(-scale, scale);
  return v;
}

TEST(Dynamics, KineticEnergyMatchesTheBodiesGeometry) {
  const RobotParams p = withPayload();
  RandomStates rnd(31);
  for (int i = 0; i < 200; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = randomRates(rnd, 3.0);  // any q_dot: M is defined off the constraints too
    const double want = geometricKineticEnergy(p, c, qd);
    EXPECT_NEAR(kineticEnergy(p, c, qd), want, kFdRel * want);
    EXPECT_NEAR(0.5 * qd.dot(massMatrix(p, c) * qd), want, kFdRel * want);
  }
}

TEST(Dynamics, MassMatrixIsSymmetricPositiveDefinite) {
  const RobotParams p = withPayload();
  RandomStates rnd(32);
  for (int i = 0; i < 100; ++i) {
    const Matrix8 m = massMatrix(p, rnd.configuration());
    EXPECT_LT((m - m.transpose()).norm(), 1e-14 * m.norm());
    Eigen::SelfAdjointEigenSolver<Matrix8> eig(m);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST(Dynamics, MassMatrixDerivativesMatchFiniteDifferences) {
  const RobotParams p = withPayload();
  RandomStates rnd(33);
  for (int i = 0; i < 50; ++i) {
    const Configuration c = rnd.configuration();
    for (int k = 0; k < 8; ++k) {
      Configuration a = c, b = c;
      a.q[k] += kFd;
      b.q[k] -= kFd;
      const Matrix8 fd = (massMatrix(p, a) - massMatrix(p, b)) / (2 * kFd);
      const Matrix8 an = massMatrixDerivative(p, c, k);
      EXPECT_LT((fd - an).norm(), kFdRel * (1.0 + massMatrix(p, c).norm())) << "k = " << k;
    }
  }
}

Matrix8 massMatrixDot(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  Matrix8 md = Matrix8::Zero();
  for (int k = 0; k < 8; ++k) md += qd[k] * massMatrixDerivative(p, c, k);
  return md;
}

TEST(Dynamics, MdotMinusTwoCIsSkewSymmetric) {
  const RobotParams p = withPayload();
  RandomStates rnd(34);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = randomRates(rnd, 5.0);
    const Matrix8 n = massMatrixDot(p, c, qd) - 2.0 * coriolisMatrix(p, c, qd);
    EXPECT_LT((n + n.transpose()).norm(), 1e-12 * (1.0 + n.norm()));
  }
}

TEST(Dynamics, CoriolisTermIsTheLagrangiansVelocityProduct) {
  // C q_dot = M_dot q_dot - dT/dq (the velocity terms of d/dt dT/dq_dot - dT/dq).
  const RobotParams p = withPayload();
  RandomStates rnd(35);
  for (int i = 0; i < 50; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = randomRates(rnd, 4.0);
    Vector8 dtdq;
    for (int k = 0; k < 8; ++k) {
      Configuration a = c, b = c;
      a.q[k] += kFd;
      b.q[k] -= kFd;
      dtdq[k] = (kineticEnergy(p, a, qd) - kineticEnergy(p, b, qd)) / (2 * kFd);
    }
    const Vector8 want = massMatrixDot(p, c, qd) * qd - dtdq;
    EXPECT_LT((coriolisMatrix(p, c, qd) * qd - want).norm(), kFdRel * (1.0 + want.norm()));
    // The fast path the dynamics use is the same vector.
    EXPECT_LT((coriolisForces(p, c, qd) - coriolisMatrix(p, c, qd) * qd).norm(),
              1e-12 * (1.0 + want.norm()));
  }
}

TEST(Dynamics, ConstraintBiasIsTheDerivativeOfA) {
  const RobotParams p = test::otbot1();
  RandomStates rnd(36);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = randomRates(rnd, 4.0);
    Configuration a = c, b = c;
    a.q += kFd * qd;
    b.q -= kFd * qd;
    const Vector5 fd = (constraintMatrix(p, a) - constraintMatrix(p, b)) / (2 * kFd) * qd;
    EXPECT_LT((constraintBias(p, c, qd) - fd).norm(), kFdRel * (1.0 + fd.norm()));
  }
}

// A state on the constraints: q_dot from random axis rates.
Vector8 consistentRates(const RobotParams& p, const Configuration& c, RandomStates& rnd) {
  return ratesFromAxes(p, c, rnd.vector3(10.0));
}

TEST(Dynamics, MotorPowerEqualsTheRateOfKineticEnergy) {
  const RobotParams p = withPayload();
  RandomStates rnd(37);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = consistentRates(p, c, rnd);
    const Vector3 u = rnd.vector3(20.0);  // [N m]
    const DynamicsSolution s = forwardDynamics(p, c, qd, u, Vector8::Zero());
    const double dtdt =
        qd.dot(massMatrix(p, c) * s.qdd) + 0.5 * qd.dot(massMatrixDot(p, c, qd) * qd);
    const double power = u.dot(qd.head<3>());
    EXPECT_NEAR(dtdt, power, kRoundRel * (1.0 + std::abs(power) + qd.squaredNorm()));
    // The accelerations keep the constraints.
    EXPECT_LT((constraintMatrix(p, c) * s.qdd + constraintBias(p, c, qd)).norm(),
              1e-10 * (1.0 + s.qdd.norm()));
  }
}

TEST(Dynamics, InverseDynamicsFedToForwardReproducesTheMotion) {
  const RobotParams p = withPayload();
  RandomStates rnd(38);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = consistentRates(p, c, rnd);
    const Vector8 qdd = constrainedAcceleration(p, c, qd, rnd.vector3(30.0));
    const Vector8 ext = jointFriction(p, qd) + generalizedForce(p, c, ForcePoint::kCasterFork,
                                                                Vec2(rnd.uniform(-50, 50), 10));
    const InverseSolution inv = inverseDynamics(p, c, qd, qdd, ext);
    const DynamicsSolution fwd = forwardDynamics(p, c, qd, inv.u, ext);
    EXPECT_LT((fwd.qdd - qdd).norm(), 1e-9 * (1.0 + qdd.norm()));
    EXPECT_LT((fwd.lambda - inv.lambda).norm(), 1e-8 * (1.0 + inv.lambda.norm()));
  }
  // A q_ddot that breaks the constraints is refused, not silently absorbed.
  const Configuration c = rnd.configuration();
  Vector8 bad = Vector8::Zero();
  bad[kX] = 1.0;
  EXPECT_THROW(inverseDynamics(p, c, Vector8::Zero(), bad, Vector8::Zero()), std::invalid_argument);
}

// SmallLu against Eigen's PartialPivLU on random systems, on ones whose leading entry is zero
// (no solve without pivoting) or tiny (without pivoting, a multiplier of 1e13 and the error
// with it); a singular system gives non-finite values.
TEST(SmallLu, SolvesAsEigensPartialPivLu) {
  RandomStates rnd(43);
  using M5 = Eigen::Matrix<double, 5, 5>;
  using V5 = Eigen::Matrix<double, 5, 1>;
  auto check = [](const M5& a, const V5& b) {
    const V5 x = SmallLu<5>(a).solve(b);
    const V5 ref = Eigen::PartialPivLU<M5>(a).solve(b);
    EXPECT_LT((a * x - b).norm(), 1e-12 * (1.0 + a.norm() * x.norm()));
    EXPECT_LT((x - ref).norm(), 1e-10 * (1.0 + ref.norm()));
  };
  for (int n = 0; n < 100; ++n) {
    M5 a;
    V5 b;
    for (int i = 0; i < 5; ++i) {
      b[i] = rnd.uniform(-3.0, 3.0);
      for (int j = 0; j < 5; ++j) a(i, j) = rnd.uniform(-2.0, 2.0);
    }
    check(a, b);
    a(0, 0) = 0.0;
    check(a, b);
    a(0, 0) = 1e-13;
    check(a, b);
  }
  const Eigen::Matrix3d singular = Eigen::Matrix3d::Ones();
  EXPECT_FALSE(SmallLu<3>(singular).solve(Eigen::Vector3d(1, 2, 3)).allFinite());
}

// One state, several accelerations (the dynamic limiter's dozen a period): each as the forward
// dynamics has it, and the torques and forces affine in the axis accelerations, which the
// limiter's closed-form scale and DemandAt's maps rely on.
TEST(Dynamics, InverseDynamicsAtOneStateServesEveryAccelerationAffinely) {
  const RobotParams p = withPayload();
  RandomStates rnd(39);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = consistentRates(p, c, rnd);
    const Vector8 ext = jointFriction(p, qd);
    const InverseDynamicsAt at(p, c, qd, ext);
    const Vector3 a1 = rnd.vector3(30.0), a2 = rnd.vector3(30.0);
    const double s = rnd.uniform(-2.0, 2.0);
    InverseSolution inv[4];
    const Vector3 accels[4] = {Vector3::Zero(), a1, a2, a1 + s * (a2 - a1)};
    for (int k = 0; k < 4; ++k) {
      const Vector8 qdd = at.acceleration(accels[k]);
      EXPECT_LT((qdd - constrainedAcceleration(p, c, qd, accels[k])).norm(),
                1e-12 * (1.0 + qdd.norm()));
      inv[k] = at.solve(qdd);
      const DynamicsSolution fwd = forwardDynamics(p, c, qd, inv[k].u, ext);
      EXPECT_LT((fwd.qdd - qdd).norm(), 1e-9 * (1.0 + qdd.norm()));
    }
    // The affine maps give the same, for any acceleration.
    const InverseDynamicsAt::Affine map = at.affine();
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector4d one_a(1.0, accels[k][0], accels[k][1], accels[k][2]);
      const Vector8 qdd = at.acceleration(accels[k]), sol = map.solution * one_a;
      EXPECT_LT((map.qdd * one_a - qdd).norm(), 1e-12 * (1.0 + qdd.norm()));
      EXPECT_LT((sol.head<3>() - inv[k].u).norm(), 1e-9 * (1.0 + inv[k].u.norm()));
      EXPECT_LT((sol.tail<5>() - inv[k].lambda).norm(), 1e-9 * (1.0 + inv[k].lambda.norm()));
    }
    const Vector3 u_blend = inv[1].u + s * (inv[2].u - inv[1].u);
    const Vector5 l_blend = inv[1].lambda + s * (inv[2].lambda - inv[1].lambda);
    EXPECT_LT((inv[3].u - u_blend).norm(), 1e-9 * (1.0 + inv[3].u.norm()));
    EXPECT_LT((inv[3].lambda - l_blend).norm(), 1e-8 * (1.0 + inv[3].lambda.norm()));
  }
  const Configuration c = rnd.configuration();
  Vector8 nan = Vector8::Zero();
  nan[kX] = std::nan("");
  EXPECT_THROW(InverseDynamicsAt(p, c, nan, Vector8::Zero()), std::invalid_argument);
  const InverseDynamicsAt at(p, c, Vector8::Zero(), Vector8::Zero());
  EXPECT_THROW(at.acceleration(Vector3(0.0, std::nan(""), 0.0)), std::invalid_argument);
  Vector8 bad = Vector8::Zero();
  bad[kX] = 1.0;
  EXPECT_THROW(at.solve(bad), std::invalid_argument);
}

// Newton for the whole robot: the ground's horizontal forces (plus any external force) equal
// the total mass times the acceleration of the centre of mass, computed here from the geometry.
TEST(Dynamics, HeldRateAccelerationsKeepTheConstraints) {
  const RobotParams p = test::otbot1();
  RandomStates rnd(41);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector3 nu = rnd.vector3(10.0);
    const Vector8 qd = ratesFromAxes(p, c, nu);
    const Vector8 a = heldRateAccelerations(p, c, nu);
    // What the differentiated constraints give for zero axis accelerations ...
    EXPECT_LT((a - constrainedAcceleration(p, c, qd, Vector3::Zero())).norm(),
              1e-10 * (1.0 + a.norm()));
    // ... and the derivative of N(q) nu along the motion.
    Configuration fwd = c, back = c;
    fwd.q += kFd * qd;
    back.q -= kFd * qd;
    const Vector8 fd = (ratesFromAxes(p, fwd, nu) - ratesFromAxes(p, back, nu)) / (2 * kFd);
    EXPECT_LT((a - fd).norm(), kFdRel * (1.0 + a.norm()));
  }
}

TEST(Dynamics, NullSpaceDynamicsEqualTheFullSolution) {
  const RobotParams p = withPayload();
  RandomStates rnd(42);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector3 nu = rnd.vector3(10.0), u = rnd.vector3(20.0);
    const Vector8 qd = ratesFromAxes(p, c, nu);
    const Vector8 ext = jointFriction(p, qd) +
                        generalizedForce(p, c, ForcePoint::kCentre, Vec2(rnd.uniform(-90, 90), 30));
    const DynamicsSolution full = forwardDynamics(p, c, qd, u, ext);
    EXPECT_LT((axisAccelerations(p, c, nu, u, ext) - full.qdd.head<3>()).norm(),
              1e-10 * (1.0 + full.qdd.norm()));
  }
}

TEST(Dynamics, ContactForcesBalanceTheCentreOfMassAcceleration) {
  const RobotParams p = withPayload();
  RandomStates rnd(39);
  for (int i = 0; i < 100; ++i) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = consistentRates(p, c, rnd);
    const Vec2 push(rnd.uniform(-80, 80), rnd.uniform(-80, 80));
    const Vector8 ext = generalizedForce(p, c, ForcePoint::kCasterFork, push);
    const DynamicsSolution s = forwardDynamics(p, c, qd, rnd.vector3(15.0), ext);
    auto at = [&](double t) {
      Configuration x = c;
      x.q += t * qd + 0.5 * t * t * s.qdd;
      return centreOfMass(p, x);
    };
    auto second = [&](double h) { return ((at(h) - 2.0 * at(0.0) + at(-h)) / (h * h)).eval(); };
    const Vec2 a_g = (4.0 * second(5e-4) - second(1e-3)) / 3.0;  // Richardson: O(h^4)
    const ContactForces f = contactForces(p, c, s.lambda);
    const Vec2 sum = f.left + f.right + f.caster + push;
    EXPECT_LT((sum - p.totalMass() * a_g).norm(), 1e-4 * (1.0 + sum.norm())) << i;
  }
}

TEST(Dynamics, StaticNormalLoadsCarryTheWeight) {
  const RobotParams p = test::otbot1();
  const Configuration c = Configuration::fromPose(1, 2, 0.3, 0.3, -kPi / 2);
  const std::array<double, 3> n = staticNormalLoads(p, c);
  EXPECT_NEAR(n[0] + n[1] + n[2], p.totalMass() * kGravity, 1e-9);
  EXPECT_NEAR(n[0], n[1], 1e-9);  // symmetric robot, caster on the axis
  for (double v : n) EXPECT_GT(v, 0.0);
}

TEST(Dynamics, FreeMotionConservesKineticEnergy) {
  const RobotParams p = test::otbot1();  // no friction
  RandomStates rnd(40);
  Configuration c = Configuration::fromPose(0, 0, 0, 0.5, 0.3);
  Vector8 qd = ratesFromAxes(p, c, Vector3(6.0, 9.0, 1.5));  // turning, caster swinging
  const double t0 = kineticEnergy(p, c, qd);
  auto none = [](double, const Configuration&, const Vector8&) { return Vector8::Zero().eval(); };
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {  // 10 s at 1 kHz, zero torque
    stepDynamics(p, c, qd, Vector3::Zero(), k * 1e-3, 1e-3, Integrator::kRk4, none);
    worst = std::max(worst, std::abs(kineticEnergy(p, c, qd) - t0) / t0);
  }
  EXPECT_LT(worst, 1e-6);
  // q_dot = N(q) nu at every stage: the velocity constraints hold to rounding after 10 s.
  EXPECT_LT((constraintMatrix(p, c) * qd).cwiseAbs().maxCoeff(), 1e-14 * qd.norm());
  // Forward Euler, the paper's integrator, is much worse at the same step.
  Configuration ce = Configuration::fromPose(0, 0, 0, 0.5, 0.3);
  Vector8 qe = ratesFromAxes(p, ce, Vector3(6.0, 9.0, 1.5));
  for (int k = 0; k < 10000; ++k) {
    stepDynamics(p, ce, qe, Vector3::Zero(), k * 1e-3, 1e-3, Integrator::kEuler, none);
  }
  EXPECT_GT(std::abs(kineticEnergy(p, ce, qe) - t0) / t0, 100.0 * worst);
}

TEST(Dynamics, ViscousFrictionOnlyDissipates) {
  RobotParams p = test::otbot1();
  p.friction_wheel = 0.5;
  p.friction_caster_fork = 0.05;
  Configuration c = Configuration::fromPose(0, 0, 0, 0.5, 0.3);
  Vector8 qd = ratesFromAxes(p, c, Vector3(6.0, 9.0, 1.5));
  auto friction = [&](double, const Configuration&, const Vector8& v) {
    return jointFriction(p, v);
  };
  double prev = kineticEnergy(p, c, qd);
  for (int k = 0; k < 2000; ++k) {
    stepDynamics(p, c, qd, Vector3::Zero(), k * 1e-3, 1e-3, Integrator::kRk4, friction);
    const double now = kineticEnergy(p, c, qd);
    ASSERT_LE(now, prev * (1.0 + 1e-12));
    prev = now;
  }
}

TEST(Dynamics, NonFiniteInputIsRefused) {
  const RobotParams p = test::otbot1();
  Configuration c;
  const Vector8 z = Vector8::Zero();
  EXPECT_THROW(forwardDynamics(p, c, z, Vector3(std::nan(""), 0, 0), z), std::invalid_argument);
  Vector8 bad = z;
  bad[kBeta] = INFINITY;
  EXPECT_THROW(forwardDynamics(p, c, bad, Vector3::Zero(), z), std::invalid_argument);
  c.q[kX] = std::nan("");
  EXPECT_THROW(inverseDynamics(p, c, z, z, z), std::invalid_argument);
}

}  // namespace
}  // namespace odd
