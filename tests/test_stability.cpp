// Static tip-over margin (section 6.1) against a hand-computed symmetric case and payloads; the
// zero-moment point in motion: the mass points' accelerations against finite differences of
// their positions, the static special case, a straight acceleration and a steady turn by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/dynamics.h"
#include "offset_diff_drive/stability.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::RandomStates;

RobotParams loaded() {
  RobotParams p = test::otbot1();
  p.payload_mass = 40.0;  // [kg]
  p.payload_x = 0.10;     // [m]
  p.payload_y = -0.05;
  p.h_payload = 0.6;
  return p;
}

Vector8 randomVector8(RandomStates& rnd, double scale) {
  Vector8 v;
  for (int i = 0; i < 8; ++i) v[i] = rnd.uniform(-scale, scale);
  return v;
}

TEST(Stability, SymmetricCaseMatchesHandComputation) {
  const RobotParams p = test::otbot1();
  // Chassis along +x, caster trailing on the axis: K = (d4 - d3, 0).
  const Configuration c = Configuration::fromPose(0, 0, 0, 0, -kPi / 2);
  const double M = p.totalMass();
  const double xg = (2 * p.m_w * -p.d1 + p.m_cf * (p.d4 - p.d3 / 2) + p.m_cw * (p.d4 - p.d3)) / M;
  const Vec2 g = centreOfMass(p, c);
  EXPECT_NEAR(g.x(), xg, 1e-12);
  EXPECT_NEAR(g.y(), 0.0, 1e-12);
  // Edges: the axle (x = -d1) and the two from the wheels to K.
  const Vec2 wl(-p.d1, p.d2 / 2), k(p.d4 - p.d3, 0);
  const Vec2 e = (k - wl).normalized();
  const double side = std::abs(cross(e, g - wl));
  EXPECT_NEAR(tipoverMargin(p, c), std::min(xg + p.d1, side), 1e-12);
  EXPECT_GT(tipoverMargin(p, c), 0.0);
}

TEST(Stability, PayloadOffsetTurnsWithThePlatformAndCanTip) {
  RobotParams p = test::otbot1();
  p.payload_mass = 200.0;  // [kg]
  p.payload_y = 0.5;       // [m] to the platform's left
  const Configuration facing_x = Configuration::fromPose(0, 0, 0.0, 0.0, -kPi / 2);
  EXPECT_LT(tipoverMargin(p, facing_x), 0.0);  // beyond the left edge: it would tip
  // Turning the platform by -90 deg swings the payload forward, along the chassis axis.
  const Configuration facing_down = Configuration::fromPose(0, 0, -kPi / 2, 0.0, -kPi / 2);
  EXPECT_NEAR(centreOfMass(p, facing_down).y(),
              centreOfMass(p, facing_x).y() - 0.5 * 200.0 / p.totalMass(), 1e-12);
  EXPECT_GT(tipoverMargin(p, facing_down), tipoverMargin(p, facing_x));
  // A payload on the axis does not care about theta_p.
  p.payload_y = 0.0;
  EXPECT_NEAR(tipoverMargin(p, facing_x), tipoverMargin(p, facing_down), 1e-12);
}

TEST(Stability, CasterAngleMovesTheSupportTriangle) {
  const RobotParams p = test::otbot1();
  const double trailing = tipoverMargin(p, Configuration::fromPose(0, 0, 0, 0, -kPi / 2));
  const double sideways = tipoverMargin(p, Configuration::fromPose(0, 0, 0, 0, 0.0));
  EXPECT_GT(std::abs(trailing - sideways), 1e-4);
  // Rigid motions of the whole robot do not change it.
  const double moved = tipoverMargin(p, Configuration::fromPose(3, -2, 1.0, 1.0, -kPi / 2));
  EXPECT_NEAR(moved, tipoverMargin(p, Configuration::fromPose(0, 0, 0.0, 0.0, -kPi / 2)), 1e-12);
}


TEST(DynamicSupport, MassAccelerationsAreTheSecondDerivativesOfThePositions) {
  const RobotParams p = loaded();
  RandomStates rnd(7);
  for (int n = 0; n < 200; ++n) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = randomVector8(rnd, 3.0), qdd = randomVector8(rnd, 10.0);
    // Along q(t) = q + qd t + qdd t^2 / 2 the second derivative at 0 is J qdd + qd^T H qd.
    auto at = [&](double t) {
      Configuration x = c;
      x.q += t * qd + 0.5 * t * t * qdd;
      return massPoints(p, x);
    };
    const double h = 1e-4;
    const MassPoints plus = at(h), mid = at(0.0), minus = at(-h);
    const MassAccelerations a = massAccelerations(p, c, qd, qdd);
    for (int i = 0; i < kMassBodyCount; ++i) {
      const Vec2 fd = (plus[i].at - 2.0 * mid[i].at + minus[i].at) / (h * h);
      EXPECT_LT((a[i] - fd).norm(), 1e-5 * (1.0 + fd.norm())) << "body " << i << ", state " << n;
    }
  }
}

TEST(DynamicSupport, AtRestAndAtConstantVelocityItIsTheStaticSupport) {
  const RobotParams p = loaded();
  RandomStates rnd(8);
  for (int n = 0; n < 50; ++n) {
    const Configuration c = rnd.configuration();
    const Support s = support(p, c);
    EXPECT_EQ(s.zmp, s.com);
    const Support rest = dynamicSupport(p, c, Vector8::Zero(), Vector8::Zero());
    EXPECT_LT((rest.zmp - s.com).norm(), 1e-12);
    EXPECT_NEAR(rest.tipoverMargin(), s.tipoverMargin(), 1e-12);
    // Translating at constant velocity: no acceleration anywhere.
    Vector8 qd = Vector8::Zero();
    qd[kX] = rnd.uniform(-2, 2);
    qd[kY] = rnd.uniform(-2, 2);
    const Support moving = dynamicSupport(p, c, qd, Vector8::Zero());
    EXPECT_LT((moving.zmp - s.com).norm(), 1e-12);
  }
}

// dynamicSupportMap is dynamicSupport for every q_ddot: the zero-moment point affine in it.
TEST(DynamicSupport, ItsAffineMapIsItForEveryAcceleration) {
  const RobotParams p = loaded();
  RandomStates rnd(9);
  for (int n = 0; n < 50; ++n) {
    const Configuration c = rnd.configuration();
    const Vector8 qd = randomVector8(rnd, 3.0);
    const SupportMap map = dynamicSupportMap(p, c, qd);
    for (int k = 0; k < 3; ++k) {
      const Vector8 qdd = k == 0 ? Vector8::Zero() : randomVector8(rnd, 20.0);
      const Support s = dynamicSupport(p, c, qd, qdd);
      EXPECT_LT((map.at_rest_accel.zmp + map.zmp_slope * qdd - s.zmp).norm(), 1e-12) << n;
      EXPECT_EQ(map.at_rest_accel.com, s.com);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(map.at_rest_accel.triangle[i], s.triangle[i]);
    }
  }
}

// Chassis along +x, caster trailing on the axis (K = (d4 - d3, 0)), at rest, both wheels
// accelerating alike: every body accelerates by a along e1, the caster wheel spins up.
TEST(DynamicSupport, StraightAccelerationTransfersLoadAndTorqueAsByHand) {
  const RobotParams p = test::otbot1();
  const Configuration c = Configuration::fromPose(0, 0, 0, 0, -kPi / 2);
  const Vector8 qd = Vector8::Zero();
  const double a_wheel = 4.0;  // [rad/s^2]
  const Vector8 qdd = constrainedAcceleration(p, c, qd, Vector3(a_wheel, a_wheel, 0.0));
  const Vec2 a_p(qdd[kX], qdd[kY]);
  const double a = a_p.x();  // [m/s^2] along e1
  ASSERT_NEAR(std::abs(a), p.R * a_wheel, 1e-12);
  ASSERT_NEAR(a_p.y(), 0.0, 1e-12);
  for (const Vec2& ai : massAccelerations(p, c, qd, qdd)) EXPECT_LT((ai - a_p).norm(), 1e-12);

  // Load transfer: moments about the axle line x = -d1 of the weight and the inertial forces.
  const double m = p.totalMass();
  const double mh = p.m_b * p.h_chassis + 2 * p.m_w * p.R + p.m_p * p.h_platform +
                    p.m_cf * 0.5 * (p.h_caster_swivel + p.Rc) + p.m_cw * p.Rc;
  const double x_com = centreOfMass(p, c).x();
  const double arm = p.d4 - p.d3 + p.d1;  // axle to caster contact
  const double n_caster = (m * kGravity * (x_com + p.d1) - mh * a) / arm;
  const double n_wheel = 0.5 * (m * kGravity - n_caster);
  const std::array<double, 3> n = normalLoads(p, dynamicSupport(p, c, qd, qdd));
  EXPECT_NEAR(n[2], n_caster, 1e-9);
  EXPECT_NEAR(n[0], n_wheel, 1e-9);
  EXPECT_NEAR(n[1], n_wheel, 1e-9);
  EXPECT_LT(a > 0 ? n[2] - staticNormalLoads(p, c)[2] : staticNormalLoads(p, c)[2] - n[2], 0.0)
      << "accelerating forward unloads the caster ahead of the axle";

  // Torques: the caster wheel's spin-up is a rolling force I_cw a / Rc^2 against the motion; the
  // wheels push the mass and that, and spin themselves up.
  const InverseSolution inv = inverseDynamics(p, c, qd, qdd, Vector8::Zero());
  const double force = m * a + p.I_cw_ax * a / (p.Rc * p.Rc);  // both wheels together [N]
  const double torque = std::abs(p.I_w_ax * a_wheel + p.R * 0.5 * std::abs(force));
  EXPECT_NEAR(inv.u[0], inv.u[1], 1e-9);
  EXPECT_NEAR(std::abs(inv.u[0]), torque, 1e-9);
  EXPECT_GT(inv.u[0] * a_wheel, 0.0) << "the torque drives the wheel the way it accelerates";
  EXPECT_NEAR(inv.u[2], 0.0, 1e-9);
}

// The whole robot turning as one rigid body about a point O at rate w (phi and beta held): each
// mass point accelerates by -w^2 (x_i - O), and the zero-moment point moves outwards by
// w^2 sum_i m_i h_i (x_i - O) / (g m).
TEST(DynamicSupport, ASteadyTurnLoadsTheOuterWheel) {
  const RobotParams p = loaded();
  const Configuration c = Configuration::fromPose(0.3, -0.2, 0.4, 0.4, -kPi / 2);
  const Vec2 e2 = chassisLeft(c.thetaC());
  const BodyPoints b = bodyPoints(p, c);
  const Vec2 centre = b.axle + 1.5 * e2;  // turning left about a point 1.5 m left of the axle
  const double w = 1.2;                   // [rad/s]
  Vector8 qd = Vector8::Zero(), qdd = Vector8::Zero();
  qd[kThetaP] = w;
  qd.segment<2>(kX) = w * perp(c.p() - centre);
  qdd.segment<2>(kX) = -w * w * (c.p() - centre);

  const MassPoints m = massPoints(p, c);
  Vec2 shift = Vec2::Zero();
  for (const MassPoint& mp : m) shift += mp.mass * mp.height * (mp.at - centre);
  shift *= w * w / (kGravity * p.totalMass());
  const Support s = dynamicSupport(p, c, qd, qdd);
  EXPECT_LT((s.zmp - (s.com + shift)).norm(), 1e-12);
  const std::array<double, 3> n = normalLoads(p, s), n0 = staticNormalLoads(p, c);
  EXPECT_NEAR(n[0] + n[1] + n[2], p.totalMass() * kGravity, 1e-9);
  EXPECT_LT(n[0], n0[0]) << "the inner (left) wheel unloads";
  EXPECT_GT(n[1], n0[1]) << "the outer (right) wheel takes the load";
  EXPECT_LT(s.tipoverMargin(), support(p, c).tipoverMargin());
}

}  // namespace
}  // namespace odd
