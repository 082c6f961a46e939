// The planner's speed along a path bounded by the dynamics (path_dynamics.h): the caster trails
// its swivel; the driven state's axis rates move p along the path with the chassis turning with
// it, and their derivative along s; the speed limit on an arc is the largest that keeps the
// bounds; every sample of a profile keeps them; in the runner, the drive's limiter has little
// left to do on a plan so timed.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/drive/dynamic_limiter.h"
#include "offset_diff_drive/path_dynamics.h"
#include "offset_diff_drive/scenario.h"
#include "test_fixtures.h"

namespace odd {
namespace {

PathDynamics on(const RobotParams& p) {
  PathDynamics d;
  d.robot = p;
  d.bounds.enabled = true;
  return d;
}

// A path as strategy A drives it: the chassis at gamma_goal from the tangent.
DrivenPath driven(const RobotParams& p, const Path& path) {
  return [&p, path](double s) {
    const PathPose pose = path.at(s);
    return DrivenPoint{pose.heading - gammaForCurvature(p.d1, pose.curvature), pose.curvature};
  };
}

TEST(PathDynamics, TheCasterTrailsBehindItsSwivel) {
  const RobotParams p = test::otbot1();
  for (const double heading : {0.0, 0.7, -2.0}) {
    // Pure pull along `heading`: the chassis axis points the other way.
    const double theta_c = heading - kPi;
    const Configuration c = Configuration::fromPose(0, 0, 0.3, theta_c, 0.4);
    const Vector3 nu = axesFromTwist(p, theta_c, Vector3(std::cos(heading), std::sin(heading), 0));
    const double beta = trailingCasterAngle(p, c, nu);
    Configuration at = c;
    at.q[kBeta] = beta;
    EXPECT_NEAR(ratesFromAxes(p, at, nu)[kBeta], 0.0, 1e-9);
    // Behind the swivel, against the motion: the fork points back along it.
    EXPECT_NEAR(casterFork(theta_c, beta).dot(unit(heading)), -1.0, 1e-9) << heading;
    at.q[kBeta] = beta + 0.01;  // and stable: turned off it, it turns back
    EXPECT_LT(ratesFromAxes(p, at, nu)[kBeta], 0.0);
  }
  EXPECT_THROW(trailingCasterAngle(p, Configuration{}, Vector3::Zero()), std::invalid_argument);
}

TEST(PathDynamics, TheDrivenStateMovesPAlongThePathWithTheChassisTurningWithIt) {
  const RobotParams p = test::otbot1();
  Path path(Vec2::Zero(), 0.3);
  path.append(0.0, 1.0);
  path.append(1.0 / 1.5, 1.0);
  path.append(-1.0 / 2.0, 1.0);
  const DrivenPath d = driven(p, path);
  for (const double s : {0.5, 1.5, 2.5}) {
    const DrivenState x = drivenState(p, Drive::kPull, d, s, path.length(), 0.2);
    const PathPose pose = path.at(s);
    // J n: p's velocity per unit of speed along the tangent, the platform not turning.
    const Vector3 twist = jacobian(p, x.c.thetaC()) * x.n;
    EXPECT_NEAR(twist[0], std::cos(pose.heading), 1e-12);
    EXPECT_NEAR(twist[1], std::sin(pose.heading), 1e-12);
    EXPECT_NEAR(twist[2], 0.0, 1e-12);
    // The chassis turns with the path (eq. 22): theta_c' = -phi' = kappa.
    EXPECT_NEAR(ratesFromAxes(p, x.c, x.n)[kThetaP] - x.n[2], pose.curvature, 1e-9) << s;
    // On a line and on an arc the axis rates do not change along the path.
    EXPECT_LT(x.n_s.norm(), 1e-6) << s;
    EXPECT_NEAR(x.c.q[kThetaP], 0.2, 1e-15);
  }
  // Where the curvature changes along s (a ramp), dn/ds is the rates' difference along it.
  auto ramp = [&](double s) {
    const double kappa = 0.4 * s;
    return DrivenPoint{0.2 * s * s - gammaForCurvature(p.d1, kappa), kappa};
  };
  const DrivenState x = drivenState(p, Drive::kPull, ramp, 1.0, 2.0, 0.0);
  const Vector3 ahead = drivenState(p, Drive::kPull, ramp, 1.001, 2.0, 0.0).n;
  const Vector3 behind = drivenState(p, Drive::kPull, ramp, 0.999, 2.0, 0.0).n;
  EXPECT_GT(x.n_s.norm(), 0.1);
  EXPECT_LT((x.n_s - (ahead - behind) / 0.002).norm(), 1e-3 * x.n_s.norm());
}

TEST(PathDynamics, DisabledItIsTheTrapezoid) {
  const RobotParams p = test::otbot1Loaded();
  Path path(Vec2::Zero(), 0.0);
  path.append(1.0, 2.0);
  PathDynamics d = on(p);
  d.bounds.enabled = false;
  const BoundedProfile b = dynamicProfile(d, driven(p, path), path.length(), 0.2, 0.0, 1.5, 0.5);
  const TrapezoidalProfile t(path.length(), 0.2, 1.5, 0.5);
  EXPECT_NEAR(b.duration(), t.duration(), 1e-9);
  for (double x = 0.0; x < t.duration(); x += 0.05) EXPECT_NEAR(b.s(x), t.s(x), 1e-9);
}

// Whether the driven state at speed v and path acceleration a keeps the bounds, with a
// tolerance for what the samples decide to first order in their step.
DemandBound crossedAt(const PathDynamics& d, const DrivenState& x, double v, double a,
                      double tolerance) {
  DynamicBounds b = d.planned();
  b.torque_fraction *= 1.0 + tolerance;
  b.traction_use += tolerance;
  b.margin -= tolerance * 0.1;
  const DemandAt at(d.robot, x.c, v * x.n);
  return at.crossed(at.demand(a * x.n + v * v * x.n_s), b);
}

TEST(PathDynamics, OnAnArcTheSpeedIsTheLargestThatKeepsTheBounds) {
  const RobotParams p = test::otbot1Loaded();
  const PathDynamics d = on(p);
  Path path(Vec2::Zero(), 0.0);
  path.append(0.0, 2.0);
  path.append(1.0, 2.0);  // radius 1 m
  path.append(0.0, 2.0);
  const BoundedProfile b = dynamicProfile(d, driven(p, path), path.length(), 0.0, 0.0, 2.0, 1.0);
  const auto& s = b.sampleLengths();
  const auto& v = b.sampleSpeeds();
  // Midway on the arc: held there, a little faster crosses a bound (the centripetal load
  // transfer off the inner wheel and the outer one's friction).
  const size_t mid = s.size() / 2;
  ASSERT_NEAR(s[mid], 3.0, 0.02);
  const DrivenState x = drivenState(p, Drive::kPull, driven(p, path), s[mid], 6.0, 0.0);
  EXPECT_LT(v[mid], 1.8) << "the arc is slower than v_max";
  EXPECT_GT(v[mid], 0.3);
  EXPECT_EQ(crossedAt(d, x, v[mid], 0.0, 0.0), DemandBound::kNone);
  EXPECT_NE(crossedAt(d, x, v[mid] * 1.01, 0.0, 0.0), DemandBound::kNone);
  // Every step keeps the bounds at its start's speed and the acceleration it takes.
  double peak_before = 0.0;
  for (size_t i = 0; i + 1 < s.size(); ++i) {
    const double h = s[i + 1] - s[i];
    const double a = (v[i + 1] * v[i + 1] - v[i] * v[i]) / (2.0 * h);
    const DrivenState xi = drivenState(p, Drive::kPull, driven(p, path), s[i], 6.0, 0.0);
    EXPECT_EQ(crossedAt(d, xi, v[i], a, 0.02), DemandBound::kNone) << "at s = " << s[i];
    if (s[i] < 2.0) peak_before = std::max(peak_before, v[i]);
  }
  EXPECT_GT(peak_before, v[mid] + 0.1) << "faster on the line before the arc";
  EXPECT_TRUE(b.withinLimits());
}

TEST(PathDynamics, InTheRunnerTheDrivesLimiterHasLittleLeftToDoOnAPlanSoTimed) {
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/arcs.yaml"));
  Path path(Vec2::Zero(), 0.0);
  path.append(0.0, 1.0);
  path.append(1.0 / 1.2, 1.5);
  path.append(-1.0 / 1.5, 1.5);
  path.append(0.0, 1.0);
  sc.path = path;
  sc.ramp_length = 0.3;
  sc.limits.v_max = 1.5;
  sc.limits.a_max = 1.0;
  sc.payload = Scenario::Payload{60.0, 0.15, 0.05, 0.7, false};
  const RobotParams p = sc.robot();
  DynamicBounds bounds;
  const Vector3 accel(20.0, 20.0, 10.0);  // [rad/s^2] drive_node's axes
  const SimulationResult kinematic = simulate(sc, p, {}, drive::runnerFilter(p, bounds, accel));
  sc.limits.dynamics = std::make_shared<PathDynamics>(on(p));
  const SimulationResult planned = simulate(sc, p, {}, drive::runnerFilter(p, bounds, accel));
  EXPECT_GT(kinematic.summary.rate_limited_steps, 100);
  EXPECT_LT(planned.summary.rate_limited_steps, kinematic.summary.rate_limited_steps / 10);
  std::cout << "limiter acting: " << kinematic.summary.rate_limited_steps << " periods of "
            << kinematic.samples.size() << " with the trapezoid, "
            << planned.summary.rate_limited_steps << " of " << planned.samples.size()
            << " with the dynamic profile; " << kinematic.summary.duration << " s, "
            << planned.summary.duration << " s\n";
}

}  // namespace
}  // namespace odd
