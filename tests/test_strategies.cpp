// The driving strategies of section 5 (strategies.h): tangent arcs (A) and the axle ICR (B),
// alone and through the runner on the arcs scenarios.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/path.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/simulation.h"
#include "offset_diff_drive/strategies.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::fig10Path;
using test::kG1Tolerance;

StrategyLimits limits() {
  StrategyLimits l;
  l.v_max = 1.0;
  l.a_max = 0.5;
  l.dt = 0.004;
  l.radius_margin = 1.5;
  return l;
}

TEST(TangentArcs, MergeChainsAreG1AndKeepTheRadiusRule) {
  const double d1 = 0.25;
  test::RandomStates rnd(8);
  int planned = 0;
  for (int i = 0; i < 100; ++i) {
    TangentArcStrategy a(d1, fig10Path(), limits(), 1.0, 1.5);
    const Vec2 from(rnd.uniform(-1, 4), rnd.uniform(-1, 1));
    const double heading = rnd.uniform(-0.6, 0.6);
    if (!a.plan(0.0, from, heading, 0.3)) continue;
    ++planned;
    const Path& plan = a.currentPlan();
    double gp, gh;
    plan.g1Gap(&gp, &gh);
    EXPECT_LT(gp, kG1Tolerance);
    EXPECT_LT(gh, kG1Tolerance);
    EXPECT_GE(plan.minRadius(), 1.5 * d1);
    EXPECT_LT((plan.at(0).position - from).norm(), kG1Tolerance);  // starts where the robot is
    EXPECT_LT(std::abs(wrapAngle(plan.at(0).heading - heading)), kG1Tolerance);
    EXPECT_LT((plan.at(plan.length()).position - fig10Path().at(1e9).position).norm(), 1e-9);
  }
  EXPECT_GT(planned, 80);
}

TEST(TangentArcs, FirstPlanIsTangentToPurePull) {
  const RobotParams p = test::otbot1();
  TangentArcStrategy a(p.d1, fig10Path(), limits(), 1.0, 1.5);
  const double tc = 3.0;  // pull direction 3 + pi, not the path's tangent: a merge is planned
  const Configuration c = Configuration::fromPose(0, 0, 0, tc, 0);
  const Setpoint sp = a.next(0.0, c, Vec2::Zero());
  EXPECT_LT(std::abs(wrapAngle(a.currentPlan().at(0).heading - (tc + kPi))), kG1Tolerance);
  EXPECT_GT(sp.v.norm(), 0.0);
  EXPECT_LT(std::abs(wrapAngle(std::atan2(sp.v.y(), sp.v.x()) - (tc + kPi))), 0.01);
}

TEST(TangentArcs, StreamRespectsSpeedAccelerationAndTurnRate) {
  TangentArcStrategy a(0.25, fig10Path(), limits(), 1.0, 1.5);
  a.plan(0.0, Vec2::Zero(), 0.0, 0.0);
  const std::vector<Setpoint> s = a.plannedStream();
  ASSERT_GT(s.size(), 1000u);
  for (size_t i = 1; i < s.size(); ++i) {
    EXPECT_LE(s[i].v.norm(), 1.0 + 1e-9);
    EXPECT_LE(std::abs(s[i].v.norm() - s[i - 1].v.norm()) / 0.004, 0.5 + 1e-6);
    // G1 stream: the direction changes by at most kappa_max * distance per period.
    if (s[i].v.norm() > 1e-6 && s[i - 1].v.norm() > 1e-6) {
      const double turn = std::abs(wrapAngle(std::atan2(s[i].v.y(), s[i].v.x()) -
                                             std::atan2(s[i - 1].v.y(), s[i - 1].v.x())));
      EXPECT_LE(turn, 0.2 * 1.0 * 0.004 + 1e-9);
    }
    // The turn rate handed to gamma_goal is speed times the path's curvature (at most 1/5 m).
    EXPECT_LE(std::abs(s[i].omega), 0.2 * s[i].v.norm() + 1e-12);
  }
}

TEST(Strategies, RejectBrokenRadiusRuleAndBadLimits) {
  Path tight(Vec2::Zero(), 0.0);
  tight.append(1.0 / 0.3, 1.0);  // radius 0.3 m < 1.5 x 0.25 m
  EXPECT_THROW(AxleIcrStrategy(0.25, tight, 0.0, limits()), config::Error);
  EXPECT_THROW(TangentArcStrategy(0.25, tight, limits(), 1.0, 1.0), config::Error);
  StrategyLimits bad = limits();
  bad.radius_margin = 0.5;
  EXPECT_THROW(AxleIcrStrategy(0.25, fig10Path(), 0.0, bad), config::Error);
  bad = limits();
  bad.v_max = std::nan("");
  EXPECT_THROW(TangentArcStrategy(0.25, fig10Path(), bad, 1.0, 1.0), config::Error);
  // The speed a plan starts from: never backwards.
  EXPECT_THROW(AxleIcrStrategy(0.25, fig10Path(), 0.0, limits(), Drive::kPull, -0.1),
               config::Error);
  EXPECT_THROW(
      TangentArcStrategy(0.25, fig10Path(), limits(), 1.0, 1.0, Drive::kPull, std::nan("")),
      config::Error);
}

TEST(AxleIcr, CurvatureRampsUniformlyBetweenArcs) {
  AxleIcrStrategy b(0.25, fig10Path(), 1.0, limits());
  const double s1 = 5.0 * deg2rad(60);  // the first junction
  EXPECT_NEAR(b.curvature(s1 - 0.6), 0.2, 1e-12);
  EXPECT_NEAR(b.curvature(s1 - 0.5), 0.2, 1e-12);
  EXPECT_NEAR(b.curvature(s1), 0.5 * (0.2 - 0.125), 1e-12);
  EXPECT_NEAR(b.curvature(s1 + 0.25), 0.2 + 0.75 * (-0.125 - 0.2), 1e-12);
  EXPECT_NEAR(b.curvature(s1 + 0.6), -0.125, 1e-12);
}

// A junction's ramp is at most the shorter segment there, and a short piece shortens only the
// ramps at its own ends: a 2 mm straight between two arcs (a filleted plan's leftover) made
// every ramp of the path 2 mm, a step of the curvature (and of the velocity's direction) at
// each junction; now only at the straight's own two.
TEST(AxleIcr, AShortPieceShortensOnlyItsOwnRamps) {
  Path path(Vec2::Zero(), 0.0);
  path.append(0.0, 2.0);    // junction 1 at s = 2: line -> arc, ramp 0.3
  path.append(1.0, 0.5);    // junction 2 at s = 2.5: arc -> 2 mm line, ramp 2 mm
  path.append(0.0, 0.002);  // junction 3 at s = 2.502: line -> arc, ramp 2 mm
  path.append(-1.0, 0.5);   // junction 4 at s = 3.002: arc -> line, ramp 0.3
  path.append(0.0, 2.0);
  StrategyLimits l = limits();
  l.radius_margin = 1.0;
  const AxleIcrStrategy b(0.25, path, 0.3, l);
  EXPECT_NEAR(b.curvature(1.84), 0.0, 1e-12);
  EXPECT_NEAR(b.curvature(1.85 + 0.2), 0.2 / 0.3, 1e-12);  // 2 of 3 tenths up the ramp
  EXPECT_NEAR(b.curvature(2.15), 1.0, 1e-12);
  EXPECT_NEAR(b.curvature(2.4985), 1.0, 1e-12);  // the arc up to the 2 mm ramp
  EXPECT_NEAR(b.curvature(2.5), 0.5, 1e-9);
  EXPECT_NEAR(b.curvature(2.501), 0.0, 1e-9);  // the straight, between its two ramps
  EXPECT_NEAR(b.curvature(2.502), -0.5, 1e-9);
  EXPECT_NEAR(b.curvature(2.503), -1.0, 1e-9);
  EXPECT_NEAR(b.curvature(3.002 - 0.15 + 0.1), -1.0 + 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(b.curvature(3.16), 0.0, 1e-12);
  // A ramp longer than every segment: each junction ramps over its shorter segment (Fig. 10's
  // arcs are 5.2 m and 12.6 m long, its line 5 m).
  const AxleIcrStrategy whole(0.25, fig10Path(), 100.0, limits());
  const double s1 = 5.0 * deg2rad(60);
  EXPECT_NEAR(whole.curvature(s1), 0.5 * (0.2 - 0.125), 1e-12);
  EXPECT_NEAR(whole.curvature(s1 - 0.25 * s1), 0.2 + 0.25 * (-0.125 - 0.2), 1e-12);
}

// Runs the arcs scenario with its path scaled and returns the run's summary.
Summary runArcs(const std::string& file, double scale) {
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/" + file));
  sc.path = fig10Path(scale);
  return simulate(sc, loadParams(sc.params_path)).summary;
}

TEST(AxleIcr, KeepsGammaAtGoalAndErrorGrowsForTighterTurns) {
  const Summary wide = runArcs("arcs.yaml", 1.0);
  EXPECT_TRUE(wide.pull_throughout);
  EXPECT_LT(wide.max_abs_gamma_err, 1e-9);  // gamma = gamma_goal with no compensation
  EXPECT_EQ(wide.compensated_steps, 0);
  EXPECT_LT(wide.max_path_error, 1.0);                // stated bound for Fig. 10 [m]
  const Summary tight = runArcs("arcs.yaml", 0.4);    // radii 2 m and 3.2 m
  const Summary tighter = runArcs("arcs.yaml", 0.2);  // radii 1 m and 1.6 m
  EXPECT_GT(tight.max_path_error, wide.max_path_error);
  EXPECT_GT(tighter.max_path_error, tight.max_path_error);
}

TEST(TangentArcs, ReplanningMergesBackIntoThePath) {
  const Summary a = runArcs("arcs_tangent.yaml", 1.0);
  EXPECT_TRUE(a.pull_throughout);
  EXPECT_GT(a.source.replans, 10);
  EXPECT_EQ(a.source.failed_replans, 0);
  EXPECT_GE(a.source.min_planned_radius, 1.5 * 0.25);
  EXPECT_LT(a.max_path_error, 0.05);     // [m]
  EXPECT_LT(a.final_path_error, 0.005);  // [m]
  // Strategy A with replanning is far more accurate than strategy B on the same path.
  EXPECT_LT(a.max_path_error, 0.2 * runArcs("arcs.yaml", 1.0).max_path_error);
}

}  // namespace
}  // namespace odd
