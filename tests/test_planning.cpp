// Paths, biarcs, speed profiles and the driving strategies of section 5.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/path.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/simulation.h"
#include "offset_diff_drive/speed_profile.h"
#include "offset_diff_drive/strategies.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::kAngleTolerance;
using test::kPositionTolerance;

constexpr double kG1Tolerance = 1e-9;  // [m] and [rad]

Path fig10Path(double scale = 1.0) {
  Path path(Vec2::Zero(), 0.0);
  path.append(1.0 / (5.0 * scale), 5.0 * scale * deg2rad(60));
  path.append(-1.0 / (8.0 * scale), 8.0 * scale * deg2rad(90));
  path.append(0.0, 5.0);
  return path;
}

TEST(Path, ArcsAndLinesLandWhereGeometrySays) {
  Path path(Vec2(1, 1), 0.0);
  path.append(0.5, kPi);  // quarter circle of radius 2, left
  path.append(0.0, 3.0);
  const PathPose q = path.at(kPi);
  EXPECT_NEAR(q.position.x(), 3.0, kPositionTolerance);
  EXPECT_NEAR(q.position.y(), 3.0, kPositionTolerance);
  EXPECT_NEAR(q.heading, kPi / 2, kAngleTolerance);
  const PathPose e = path.at(path.length());
  EXPECT_NEAR(e.position.y(), 6.0, kPositionTolerance);
  double gp, gh;
  path.g1Gap(&gp, &gh);
  EXPECT_LT(gp, kG1Tolerance);
  EXPECT_LT(gh, kG1Tolerance);
  EXPECT_NEAR(path.minRadius(), 2.0, 1e-12);
}

TEST(Path, ClosestPointOnArcsLinesAndBeyondTheEnds) {
  const Path path = fig10Path();
  test::RandomStates rnd(4);
  for (int i = 0; i < 50; ++i) {
    const double s = rnd.uniform(0, path.length());
    const PathPose q = path.at(s);
    const double off = rnd.uniform(-0.5, 0.5);  // along the normal: closer than any radius
    double d;
    const double found = path.closest(q.position + off * unit(q.heading + kPi / 2), &d);
    EXPECT_NEAR(d, std::abs(off), 1e-9);
    EXPECT_NEAR(found, s, 1e-9);
  }
  double d;
  EXPECT_NEAR(path.closest(Vec2(-1, 0), &d), 0.0, 1e-12);
  EXPECT_NEAR(d, 1.0, 1e-12);
}

TEST(Path, TailKeepsTheGeometry) {
  const Path path = fig10Path();
  const Path t = path.tail(7.3);
  EXPECT_NEAR(t.length(), path.length() - 7.3, 1e-12);
  for (double s : {0.0, 1.0, 6.0, t.length()}) {
    EXPECT_LT((t.at(s).position - path.at(7.3 + s).position).norm(), kPositionTolerance);
  }
}

TEST(Biarc, JoinsAnyTwoPosesG1) {
  test::RandomStates rnd(17);
  int built = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec2 p0(rnd.uniform(-5, 5), rnd.uniform(-5, 5)),
        p1(rnd.uniform(-5, 5), rnd.uniform(-5, 5));
    const double h0 = rnd.uniform(-kPi, kPi), h1 = rnd.uniform(-kPi, kPi);
    const auto b = biarc(p0, h0, p1, h1);
    if (!b) continue;
    ++built;
    const PathPose e1 = b->first.end(), e2 = b->second.end();
    EXPECT_LT((b->first.start - p0).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(b->first.heading - h0)), kG1Tolerance);
    EXPECT_LT((e1.position - b->second.start).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(e1.heading - b->second.heading)), kG1Tolerance);
    EXPECT_LT((e2.position - p1).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(e2.heading - h1)), kG1Tolerance);
  }
  EXPECT_GT(built, 450);
}

// Turn then straight: from any pose to any point, G1, starting along the heading, arcs of the
// radius asked for, ending at the point heading straight for it; never longer than the other
// side's path (checked by mirroring the problem), and a point straight ahead is a line.
TEST(TurnThenStraight, ReachesAnyPointG1OnTheShorterSide) {
  test::RandomStates rnd(23);
  for (int i = 0; i < 500; ++i) {
    const Vec2 p0(rnd.uniform(-5, 5), rnd.uniform(-5, 5)),
        p1(rnd.uniform(-5, 5), rnd.uniform(-5, 5));
    const double h0 = rnd.uniform(-kPi, kPi), r = rnd.uniform(0.1, 2.0);
    const std::optional<Path> path = turnThenStraight(p0, h0, r, p1);
    ASSERT_TRUE(path) << i;
    EXPECT_LT((path->at(0).position - p0).norm(), kG1Tolerance);
    EXPECT_LT(std::abs(wrapAngle(path->at(0).heading - h0)), kG1Tolerance);
    const PathPose end = path->at(path->length());
    EXPECT_LT((end.position - p1).norm(), 1e-9) << i;
    double gap_p, gap_h;
    path->g1Gap(&gap_p, &gap_h);
    EXPECT_LT(gap_p, kG1Tolerance);
    EXPECT_LT(gap_h, kG1Tolerance);
    EXPECT_GE(path->minRadius(), r * (1 - 1e-12));
    ASSERT_LE(path->segments().size(), 2u);
    EXPECT_EQ(path->segments().back().curvature, 0.0);  // it arrives straight
    // The chord from the end of the arc points at p1, so the straight part is the last.
    const Segment& arc = path->segments().front();
    if (path->segments().size() == 2) {
      EXPECT_NEAR(std::abs(arc.curvature), 1.0 / r, 1e-12);
      // Each side, found by hand: the path is never longer than either feasible one.
      for (const double side : {1.0, -1.0}) {
        const Vec2 centre = p0 + side * r * perp(unit(h0));
        const double dc = (p1 - centre).norm();
        if (dc <= r) continue;
        const double bearing = std::atan2(p1.y() - centre.y(), p1.x() - centre.x());
        const double start = std::atan2(p0.y() - centre.y(), p0.x() - centre.x());
        double sweep = side * (bearing - side * std::acos(r / dc) - start);
        sweep = std::fmod(std::fmod(sweep, 2 * kPi) + 2 * kPi, 2 * kPi);
        EXPECT_LE(path->length(), r * sweep + std::sqrt(dc * dc - r * r) + 1e-9);
      }
    }
  }
  const std::optional<Path> ahead = turnThenStraight(Vec2(1, 1), kPi / 2, 0.5, Vec2(1, 4));
  ASSERT_TRUE(ahead);
  ASSERT_EQ(ahead->segments().size(), 1u);
  EXPECT_NEAR(ahead->length(), 3.0, 1e-12);
  // Right behind: a U-turn of radius r, then straight back past the start.
  const std::optional<Path> behind = turnThenStraight(Vec2(0, 0), 0.0, 0.5, Vec2(-3, 0));
  ASSERT_TRUE(behind);
  EXPECT_GT(behind->length(), 3.0);
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), 0.0, 0.5, Vec2(0, 0)));
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), 0.0, 0.0, Vec2(1, 0)));
  EXPECT_FALSE(turnThenStraight(Vec2(0, 0), std::nan(""), 0.5, Vec2(1, 0)));
}

TEST(TrapezoidalProfile, RespectsLimitsAndEndsAtRest) {
  for (auto [len, v0] : {std::pair{10.0, 0.0}, {0.5, 0.0}, {10.0, 0.8}, {10.0, 1.6}}) {
    const TrapezoidalProfile p(len, v0, 1.0, 0.5);
    EXPECT_TRUE(p.withinLimits());
    const double dt = 1e-3;
    double prev_v = p.v(0);
    EXPECT_NEAR(prev_v, v0, 1e-12);
    for (double t = dt; t < p.duration() + 0.1; t += dt) {
      const double v = p.v(t);
      EXPECT_LE(v, std::max(1.0, v0) + 1e-12);
      EXPECT_LE(std::abs(v - prev_v) / dt, 0.5 + 1e-9);
      EXPECT_NEAR((p.s(t) - p.s(t - dt)) / dt, 0.5 * (v + prev_v), 1e-6);  // s' = v
      prev_v = v;
    }
    EXPECT_NEAR(p.s(p.duration()), len, 1e-9);
    EXPECT_EQ(p.v(p.duration() + 1.0), 0.0);
  }
}

TEST(TrapezoidalProfile, FlagsAStopItCannotMakeAndRejectsBadInput) {
  const TrapezoidalProfile p(0.1, 2.0, 2.0, 0.5);  // needs 4 m to stop
  EXPECT_FALSE(p.withinLimits());
  EXPECT_NEAR(p.s(p.duration()), 0.1, 1e-12);
  EXPECT_THROW(TrapezoidalProfile(1.0, 0.0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(TrapezoidalProfile(1.0, 0.0, 1.0, std::nan("")), std::invalid_argument);
}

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
  EXPECT_THROW(AxleIcrStrategy(0.25, tight, 0.0, limits()), ConfigError);
  EXPECT_THROW(TangentArcStrategy(0.25, tight, limits(), 1.0, 1.0), ConfigError);
  StrategyLimits bad = limits();
  bad.radius_margin = 0.5;
  EXPECT_THROW(AxleIcrStrategy(0.25, fig10Path(), 0.0, bad), ConfigError);
  bad = limits();
  bad.v_max = std::nan("");
  EXPECT_THROW(TangentArcStrategy(0.25, fig10Path(), bad, 1.0, 1.0), ConfigError);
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
