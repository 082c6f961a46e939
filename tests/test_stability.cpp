// Static tip-over margin (section 6.1) against a hand-computed symmetric case and payloads.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/stability.h"
#include "test_fixtures.h"

namespace odd {
namespace {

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

}  // namespace
}  // namespace odd
