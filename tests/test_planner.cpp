// The planner (planner.h) closed on a kinematic robot through drive_node's own logic with its
// default settings (DriveController: compensation in the +-25 deg band with its hysteresis, the
// acceleration limits, the odometry from the axes): every goal around the robot reached in the
// drive direction, whatever the chassis faces; reference paths followed to their end within the
// tolerance; the plans' gamma_goal within gamma_offset_max; cancel brakes; failures say why.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <vector>

#include "offset_diff_drive/drive/drive_controller.h"
#include "offset_diff_drive/planner.h"
#include "offset_diff_drive/regions.h"
#include "test_fixtures.h"

namespace odd {
namespace {

constexpr double kDt = 0.004;        // [s] the bridge's period
constexpr double kMoving = 0.02;     // [m/s] slower than this a sample is not moving

// planner -> drive_node's logic -> the robot (exact steps of the commanded axis rates) -> the
// odometry from its axes, every 4 ms; what a user would watch is recorded on the way.
struct DriveLoop {
  RobotParams p = test::moby();
  drive::DriveController core{p, drive::DriveSettings::defaults(p)};
  Configuration robot;
  double t = 0;
  // Of the moving samples (the robot's true velocity): how many, how many in pull, and the
  // largest |gamma_err| of the drive's compensation while it was applied.
  int moving = 0, pulling = 0;
  double gamma_err_max = 0;
  double goal_offset_max = 0;  // the largest |gamma_goal - pi| the drive was asked for
  bool compensation_dropped = false;  // it stopped while moving in pull
  std::vector<double> setpoint_speeds;  // [m/s] of the planner's setpoints, every period
  // The planner's odometry every this many periods, as planner_node's (chassis_state at
  // drive_node's publish_rate, 50 Hz: every 5th period), and the last it had.
  int odom_every = 1;
  int periods = 0;
  Configuration seen;
  double seen_t = 0;
  Vec2 seen_v = Vec2::Zero();

  explicit DriveLoop(double theta_c, const Vec2& at = Vec2::Zero())
      : DriveLoop(theta_c, test::moby(), at) {}
  DriveLoop(double theta_c, const RobotParams& params, const Vec2& at = Vec2::Zero()) : p(params) {
    robot = Configuration::fromPose(at.x(), at.y(), 0, theta_c, -kPi / 2);
    core.setEnabled(true);
    core.odometry().update(0.0, 1, robot.q.head<3>(), robot.q[kBeta]);
    core.odometry().set(at.x(), at.y(), 0.0);
  }
  const Configuration& odom() const { return core.odometry().configuration(); }
  double speed() const { return core.odometry().velocity().norm(); }

  void step(Planner& planner) {
    if (periods++ % odom_every == 0) {
      seen = odom();
      seen_t = t;
      seen_v = core.odometry().velocity();
    }
    const Setpoint sp = planner.next(t, seen, seen_t, seen_v);
    setpoint_speeds.push_back(sp.v.norm());
    if (planner.status().state == PlannerStatus::State::kDriving || sp.v.norm() > 0) {
      core.mux().setSetpoint(t, {sp.v, sp.wp, sp.omega}, true);
    }
    const drive::DriveStep d = core.step(t);
    const Configuration before = robot;
    robot = stepAxes(p, robot, d.axis_rates, kDt);
    t += kDt;
    core.odometry().update(t, 1, robot.q.head<3>(), robot.q[kBeta]);
    const Vec2 v = (robot.p() - before.p()) / kDt;
    if (v.norm() > kMoving) {
      ++moving;
      if (const auto g = velocityAngle(before.thetaC(), v)) pulling += std::cos(*g) < 0.0;
      if (d.comp.applied()) gamma_err_max = std::max(gamma_err_max, std::abs(d.comp.gamma_err));
      goal_offset_max = std::max(goal_offset_max, std::abs(wrapAngle(d.comp.gamma_goal - kPi)));
      if (d.comp.status == CompensationStatus::kOutsideRegion) compensation_dropped = true;
    }
  }
  /// Runs until the planner leaves driving or `seconds` pass; returns the final state.
  PlannerStatus::State run(Planner& planner, double seconds) {
    for (int i = 0; i < static_cast<int>(seconds / kDt); ++i) {
      step(planner);
      if (planner.status().state != PlannerStatus::State::kDriving) break;
    }
    return planner.status().state;
  }
  double pullFraction() const { return moving ? static_cast<double>(pulling) / moving : 1.0; }
};

PlannerSettings settings(PlannerSettings::Strategy s = PlannerSettings::Strategy::kA) {
  PlannerSettings ps;
  ps.strategy = s;
  ps.limits.v_max = 0.3;  // planner_node's defaults (config/planner.yaml)
  ps.limits.a_max = 0.3;
  return ps;
}

// The ring of issue 19: 8 goals 2 m away at every 45 deg of bearing, from a reset pose whose
// chassis faces +x (pulling is along -x, so half the goals lie "behind" the drive direction).
class Ring : public ::testing::TestWithParam<PlannerSettings::Strategy> {};

TEST_P(Ring, EveryGoalAroundTheRobotIsReachedInPull) {
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE("bearing " + std::to_string(45 * k) + " deg");
    DriveLoop loop(0.0);
    Planner planner(loop.p, settings(GetParam()));
    const double bearing = deg2rad(45.0 * k);
    const Pose2 goal{2 * std::cos(bearing), 2 * std::sin(bearing), bearing};
    ASSERT_TRUE(planner.setGoal(0, loop.odom(), goal)) << planner.status().reason;
    if (GetParam() == PlannerSettings::Strategy::kB) {
      // B's aim: its track ends at the goal (straight behind it ended 7 cm off, the aim swinging
      // from one side of the line to the other).
      EXPECT_LT((planner.plannedPath().back() - Vec2(goal[0], goal[1])).norm(), 0.005);
    }
    EXPECT_EQ(loop.run(planner, 120), PlannerStatus::State::kArrived) << planner.status().reason;
    EXPECT_LT((loop.robot.p() - Vec2(goal[0], goal[1])).norm(), 0.1);
    EXPECT_LT(std::abs(wrapAngle(loop.robot.q[kThetaP] - goal[2])), 0.1);
    EXPECT_GE(loop.pullFraction(), 0.9);
    EXPECT_GE(planner.status().drive_fraction, 0.9);  // the planner's own count agrees
    EXPECT_EQ(planner.status().drive_exits, 0);
    EXPECT_FALSE(loop.compensation_dropped);
    EXPECT_LT(loop.gamma_err_max, deg2rad(25.0));
    EXPECT_LE(loop.goal_offset_max, settings().gamma_offset_max + 1e-9);
    std::printf("  %s goal at %3d deg: %5.1f s, %5.1f %% in pull, |gamma_err| <= %4.1f deg, "
                "%.3f m off\n",
                toString(GetParam()), 45 * k, loop.t, 100 * loop.pullFraction(),
                rad2deg(loop.gamma_err_max),
                (loop.robot.p() - Vec2(goal[0], goal[1])).norm());
  }
}

INSTANTIATE_TEST_SUITE_P(Planner, Ring,
                         ::testing::Values(PlannerSettings::Strategy::kA,
                                           PlannerSettings::Strategy::kB),
                         [](const auto& info) { return std::string(toString(info.param)); });

// planner_node's odometry comes at 50 Hz, up to 20 ms old. Strategy B put its velocity at
// gamma_goal from the chassis heading it was told, which lagged the turning chassis, and
// drive_node's compensation (k = 2) doubled the lag: a U-turn to a goal 2 m behind ended
// 0.28 m off in the stack (a new user's trial). The planner turns the heading on for the
// odometry's age; both strategies reach the ring's goals with the odometry at 50 Hz as at 250.
TEST_P(Ring, GoalsAreReachedWithTheOdometryAt50Hz) {
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE("bearing " + std::to_string(45 * k) + " deg");
    DriveLoop loop(0.0);
    loop.odom_every = 5;
    Planner planner(loop.p, settings(GetParam()));
    const double bearing = deg2rad(45.0 * k);
    const Vec2 goal(2 * std::cos(bearing), 2 * std::sin(bearing));
    ASSERT_TRUE(planner.setGoal(0, loop.odom(), {goal.x(), goal.y(), bearing}));
    EXPECT_EQ(loop.run(planner, 120), PlannerStatus::State::kArrived) << planner.status().reason;
    EXPECT_LT((loop.robot.p() - goal).norm(), 0.03);
    EXPECT_GE(loop.pullFraction(), 0.9);
    std::printf("  %s goal at %3d deg, odometry at 50 Hz: %.3f m off\n", toString(GetParam()),
                45 * k, (loop.robot.p() - goal).norm());
  }
}

TEST(Planner, ThePlansKeepGammaGoalWithinTheOffsetAsked) {
  const RobotParams p = test::moby();
  PlannerSettings s = settings();
  // d1 / sin(15 deg) is larger than 1.5 d1: it decides.
  EXPECT_NEAR(s.minRadius(p.d1), p.d1 / std::sin(s.gamma_offset_max), 1e-12);
  s.gamma_offset_max = deg2rad(60.0);
  EXPECT_NEAR(s.minRadius(p.d1), 1.5 * p.d1, 1e-12);
  s = settings();
  for (const double bearing : {0.0, 1.0, 2.0, 3.0, -2.5}) {
    Planner planner(p, s);
    const Configuration q = Configuration::fromPose(0, 0, 0, 0.3, -kPi / 2);
    ASSERT_TRUE(planner.setGoal(0, q, {2 * std::cos(bearing), 2 * std::sin(bearing), 0}));
    std::vector<Vec2> pts = planner.plannedPath();
    ASSERT_GT(pts.size(), 2u);
    // The plan leaves along the pull direction (theta_c + pi): its first chord (0.05 m) lies
    // half its arc's angle off it.
    const Vec2 d = pts[1] - pts[0];
    EXPECT_LE(std::abs(wrapAngle(std::atan2(d.y(), d.x()) - (0.3 + kPi))),
              0.5 * 0.05 / s.minRadius(p.d1) * (1 + 1e-9));
  }
}

TEST(Planner, AStraightReferencePathEndsWithinTheTolerance) {
  DriveLoop loop(0.0);
  Planner planner(loop.p, settings());
  // Three poses along the pull direction (-x), as a user publishes them on 'path'.
  ASSERT_TRUE(planner.setPath(0, loop.odom(), {{0, 0, kPi}, {-1, 0, kPi}, {-2, 0, kPi}}))
      << planner.status().reason;
  EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
  EXPECT_LT((loop.robot.p() - Vec2(-2, 0)).norm(), 0.1);
  EXPECT_GE(loop.pullFraction(), 0.9);
}

TEST(Planner, ACurvedReferencePathEndsWithinTheTolerance) {
  DriveLoop loop(kPi);  // pulling along +x
  Planner planner(loop.p, settings());
  ASSERT_TRUE(planner.setPath(0, loop.odom(), {{0, 0, 0}, {2, 0, 0}, {4, 1, 0.5}}))
      << planner.status().reason;
  EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
  EXPECT_LT((loop.robot.p() - Vec2(4, 1)).norm(), 0.1);
  EXPECT_GE(loop.pullFraction(), 0.9);
}

// The orientations of goals and path poses as ROS messages carry them, by move_base's checks.
TEST(PlanarHeading, FollowsMoveBasesChecks) {
  using Kind = PlanarHeading::Kind;
  const PlanarHeading id = planarHeading(0, 0, 0, 1);
  EXPECT_EQ(id.kind, Kind::kHeading);
  EXPECT_TRUE(id.identity);
  EXPECT_EQ(id.yaw, 0.0);
  EXPECT_EQ(headingProblem(id), nullptr);
  // Any length: (0, 0, 2, 2) is 90 deg (1 - 2 (y^2 + z^2) would make it 131); -q is q's
  // rotation.
  EXPECT_NEAR(planarHeading(0, 0, 2, 2).yaw, kPi / 2, 1e-15);
  EXPECT_FALSE(planarHeading(0, 0, 2, 2).identity);
  EXPECT_NEAR(planarHeading(0, 0, -std::sin(1.25), -std::cos(1.25)).yaw, 2.5, 1e-15);
  EXPECT_EQ(planarHeading(0, 0, 0, 0).kind, Kind::kZero);     // a message's default
  EXPECT_EQ(planarHeading(0, 0, 0, 9e-4).kind, Kind::kZero);  // length^2 below 1e-6
  EXPECT_EQ(planarHeading(0, 0, 0, 1.1e-3).kind, Kind::kHeading);
  EXPECT_EQ(planarHeading(0, 0, NAN, 1).kind, Kind::kNotFinite);
  EXPECT_TRUE(std::isnan(planarHeading(INFINITY, 0, 0, 1).yaw));
  // Tilted about x by a: the z axis' z component is cos a, allowed within 1e-3 of 1
  // (a < 0.04473 rad, 2.56 deg); the yaw still that of the rotated x axis.
  for (const double a : {0.0447, 0.0448}) {
    const PlanarHeading h = planarHeading(std::sin(a / 2), 0, 0, std::cos(a / 2));
    EXPECT_EQ(h.kind, a < 0.04473 ? Kind::kHeading : Kind::kTilted) << a;
    EXPECT_EQ(h.yaw, 0.0);
    const PlanarHeading g = planarHeading(0, 3 * std::sin(a / 2), 0, 3 * std::cos(a / 2));
    EXPECT_EQ(g.kind, h.kind) << a;
  }
  // Yawed by 1 rad, then tilted by 0.3 rad about the new x axis: heading 1 all the same.
  const double c = std::cos(0.5), sn = std::sin(0.5), ct = std::cos(0.15), st = std::sin(0.15);
  const PlanarHeading tilted = planarHeading(c * st, sn * st, sn * ct, c * ct);
  EXPECT_EQ(tilted.kind, Kind::kTilted);
  EXPECT_NEAR(tilted.yaw, 1.0, 1e-15);
  EXPECT_NE(std::string(headingProblem(planarHeading(0, 0, 0, 0))).find("zero quaternion"),
            std::string::npos);
  EXPECT_NE(std::string(headingProblem(tilted)).find("tilts"), std::string::npos);
}

PlanarHeading headingAt(double yaw) {
  return planarHeading(0, 0, std::sin(yaw / 2), std::cos(yaw / 2));
}

// A nav_msgs/Path whose poses but the last carry no heading (navfn, global_planner) or the
// heading of the chord to the next pose (global_planner's forward mode) is a plan without
// tangents; otherwise each pose's heading is its tangent.
TEST(Planner, APathsPosesGiveTheirTangentsUnlessAGlobalPlannerLeftThemOut) {
  const PlanarHeading id = planarHeading(0, 0, 0, 1), zero = planarHeading(0, 0, 0, 0);
  const std::vector<Vec2> xy{{0, 0}, {-1, 0}, {-2, 0.1}, {-3, 0.3}};
  std::vector<double> tangents{1.0};
  ASSERT_FALSE(readPathPoses(xy, {id, id, zero, headingAt(1.0)}, &tangents));
  EXPECT_TRUE(tangents.empty());
  // global_planner's forward mode, windows of 1 and 2: the first pose facing the one a window
  // on, each other the chord across its window.
  std::vector<PlanarHeading> forward;
  for (const size_t w : {1u, 2u}) {
    forward.clear();
    for (size_t k = 0; k + 1 < xy.size(); ++k) {
      const Vec2 d = xy[std::min(k + w, xy.size() - 1)] - xy[k >= w ? k - w : 0];
      forward.push_back(headingAt(std::atan2(d.y(), d.x())));
    }
    forward.push_back(headingAt(2.0));
    ASSERT_FALSE(readPathPoses(xy, forward, &tangents));
    EXPECT_TRUE(tangents.empty()) << "window " << w;
  }
  // One inner pose with another heading: all of them tangents, the identity heading 0.
  forward[1] = headingAt(forward[1].yaw + 1e-5);
  ASSERT_FALSE(readPathPoses(xy, forward, &tangents));
  ASSERT_EQ(tangents.size(), 4u);
  ASSERT_FALSE(readPathPoses(xy, {id, headingAt(3.0), id, headingAt(1.0)}, &tangents));
  EXPECT_EQ(tangents, (std::vector<double>{0.0, headingAt(3.0).yaw, 0.0, headingAt(1.0).yaw}));
  // Two poses are a user's: their headings stand.
  ASSERT_FALSE(readPathPoses({{0, 0}, {1, 1}}, {id, headingAt(1.0)}, &tangents));
  EXPECT_EQ(tangents.size(), 2u);
  // Refused, naming the pose: not finite, tilted, or a zero quaternion among tangents.
  EXPECT_EQ(*readPathPoses(xy, {id, id, planarHeading(0, 0, NAN, 1), id}, &tangents),
            "pose 2: its orientation is not finite");
  EXPECT_NE(
      readPathPoses(xy, {id, planarHeading(0.5, 0, 0, 1), id, id}, &tangents)->find("pose 1: "),
      std::string::npos);
  EXPECT_NE(readPathPoses(xy, {headingAt(3.0), headingAt(3.0), headingAt(3.0), zero}, &tangents)
                ->find("pose 3: its orientation is a zero quaternion"),
            std::string::npos);
}

// The largest distance [m] from the points to the polyline.
double offPolyline(const std::vector<Vec2>& points, const std::vector<Vec2>& line) {
  double worst = 0;
  for (const Vec2& x : points) {
    double best = INFINITY;
    for (size_t k = 0; k + 1 < line.size(); ++k) {
      const Vec2 ab = line[k + 1] - line[k];
      const double u = std::clamp((x - line[k]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (x - (line[k] + u * ab)).norm());
    }
    worst = std::max(worst, best);
  }
  return worst;
}

// A global planner's plan (a point every 5 cm with a grid's noise, the goal's pose last, 2.5 cm
// on) is driven to its end in any direction: before, every plan not running along +x was
// refused ("no G1 connection"). Its reference keeps to the plan: within point_path_tolerance
// of it but at its corners, which the smallest radius rounds. Strategy B drives the plan along
// its drive direction, from half a cell beside the robot too (before, a plan from the robot at
// another heading asked for a biarc from the robot to itself).
TEST(Planner, AGlobalPlannersPlanIsDrivenInAnyDirection) {
  struct Plan {
    const char* name;
    std::vector<Vec2> xy;
    Vec2 start;  // the robot
  };
  std::vector<Plan> plans{{"west", {}, {0, 0}},
                          {"north", {}, {0, 0}},
                          {"curve", {}, {0, 0}},
                          {"corner", {}, {0, 0}},
                          {"west, half a cell off", {}, {0.02, 0.015}}};
  test::RandomStates rnd(11);
  const auto noise = [&] { return Vec2(rnd.uniform(-0.003, 0.003), rnd.uniform(-0.003, 0.003)); };
  for (int k = 0; k <= 80; ++k) {
    plans[0].xy.push_back(Vec2(-0.05 * k, 0.0) + noise());
    plans[1].xy.push_back(Vec2(0.0, 0.05 * k) + noise());
    plans[4].xy.push_back(Vec2(-0.05 * k, 0.0) + noise());
    // 2 m along -x, then 2 m along +y (a right angle), on a 5 cm grid.
    plans[3].xy.push_back(k <= 40 ? Vec2(-0.05 * k, 0.0) : Vec2(-2.0, 0.05 * (k - 40)));
  }
  for (int k = 0; k <= 40; ++k) {
    // A quarter circle of 2 m to the right from along -x.
    const double u = kPi / 2 - 0.025 * k;
    plans[2].xy.push_back(Vec2(0, -2) + 2.0 * Vec2(-std::cos(u), std::sin(u)) + noise());
  }
  const double r_min = settings().minRadius(test::moby().d1);
  for (const auto strategy : {PlannerSettings::Strategy::kA, PlannerSettings::Strategy::kB}) {
    for (const Plan& plan : plans) {
      const std::string name = plan.name;
      // B's open-loop track leaves curves (the paper's Fig. 11); across the drive direction its
      // join, a lookahead along the plan, is too tight for the radius rule.
      if (strategy == PlannerSettings::Strategy::kB && name.rfind("west", 0) != 0) continue;
      SCOPED_TRACE(name + ", strategy " + toString(strategy));
      std::vector<PlanarHeading> h(plan.xy.size(), planarHeading(0, 0, 0, 1));
      std::vector<Vec2> xy = plan.xy;
      xy.push_back(xy.back() + Vec2(0.02, 0.015));  // the goal, 2.5 cm from the last cell
      h.push_back(headingAt(kPi / 2));
      std::vector<double> tangents;
      ASSERT_FALSE(readPathPoses(xy, h, &tangents));
      ASSERT_TRUE(tangents.empty());
      DriveLoop loop(0.0, plan.start);  // pulling along -x
      Planner planner(loop.p, settings(strategy));
      ASSERT_TRUE(planner.setPlan(0, loop.odom(), xy)) << planner.status().reason;
      // What it drives within the tolerance of the plan, or a right angle's arc from its
      // corner; across the drive direction, A's merge turns from it first.
      const double bound = name == "corner" ? r_min * (1.0 - std::sqrt(0.5)) + 1e-6
                                            : settings().point_path_tolerance + 0.005;
      if (name != "north") {
        EXPECT_LE(offPolyline(planner.plannedPath(), plan.xy), bound);
      }
      EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
      const double off = (loop.robot.p() - xy.back()).norm();
      EXPECT_LT(off, 0.1);
      EXPECT_GE(loop.pullFraction(), 0.9);
      std::printf("  %s plan, strategy %s: %5.1f s, %5.1f %% in pull, %.3f m off the end\n",
                  name.c_str(), toString(strategy), loop.t, 100 * loop.pullFraction(), off);
    }
  }
  // Strategy B across its drive direction: refused, saying where and why (it said only "an arc
  // of radius 0.211 m breaks the radius rule", of an arc the user never sent).
  DriveLoop loop(0.0);
  Planner b(loop.p, settings(PlannerSettings::Strategy::kB));
  EXPECT_FALSE(b.setPlan(0, loop.odom(), plans[1].xy));
  EXPECT_NE(b.status().reason.find("joining the path at (0 m, 1 m)"), std::string::npos)
      << b.status().reason;
  EXPECT_NE(b.status().reason.find("from the robot's pull direction takes an arc of radius"),
            std::string::npos)
      << b.status().reason;
  EXPECT_NE(b.status().reason.find("under the radius rule's 0.56 m: strategy B joins a path by "
                                   "two arcs from the robot's pull direction, too tight for this "
                                   "one lookahead (1 m) along it: a longer lookahead joins it more "
                                   "gently; strategy A turns onto it first"),
            std::string::npos)
      << b.status().reason;
  // ... which it does.
  PlannerSettings longer = settings(PlannerSettings::Strategy::kB);
  longer.lookahead = 3.0;
  EXPECT_TRUE(Planner(loop.p, longer).setPlan(0, loop.odom(), plans[1].xy));
  // A plan to where the robot is (a replan at the goal) has arrived.
  ASSERT_TRUE(b.setPlan(0, loop.odom(), {{-0.5, 0}, {-0.2, 0.02}, {0.05, 0.03}}));
  EXPECT_EQ(b.status().reason, "at the plan's end");
  // A plan that ends where it starts, within the tolerance, and one that turns back.
  EXPECT_FALSE(b.setPlan(0, loop.odom(), {{1, 1}, {1.02, 1.02}, {1.01, 1.03}, {1, 1.001}}));
  EXPECT_NE(b.status().reason.find("lies within"), std::string::npos) << b.status().reason;
  EXPECT_FALSE(b.setPlan(0, loop.odom(), {{0, 0}, {-1, 0}, {-0.5, 0.001}}));
  EXPECT_NE(b.status().reason.find("turns back"), std::string::npos) << b.status().reason;
}

TEST(Planner, CancelBrakesAndEndsTheGoal) {
  DriveLoop loop(0.0);
  Planner planner(loop.p, settings());
  ASSERT_TRUE(planner.setGoal(0, loop.odom(), {-4.0, 0.0, 0.0}));
  loop.run(planner, 4.0);
  ASSERT_EQ(planner.status().state, PlannerStatus::State::kDriving);
  const double cruising = loop.speed();
  EXPECT_GT(cruising, 0.2);
  EXPECT_TRUE(planner.cancel());
  EXPECT_EQ(planner.status().state, PlannerStatus::State::kCancelled);
  EXPECT_NE(planner.status().reason.find("cancelled"), std::string::npos);
  EXPECT_FALSE(planner.cancel());  // nothing left to cancel
  for (int i = 0; i < 250; ++i) loop.step(planner);  // 1 s
  EXPECT_LT(loop.speed(), 1e-6);
  EXPECT_EQ(planner.next(loop.t, loop.odom(), loop.t, Vec2::Zero()).v, Vec2::Zero());
}

TEST(Planner, LeavingTheDriveDirectionIsCounted) {
  Planner planner(test::moby(), settings());
  Configuration q = Configuration::fromPose(0, 0, 0, 0.0, -kPi / 2);
  ASSERT_TRUE(planner.setGoal(0, q, {-3.0, 0.0, 0.0}));
  planner.next(0.004, q, 0.004, Vec2(-0.2, 0));  // pulling (against e1 = +x)
  EXPECT_TRUE(planner.status().in_drive_region);
  planner.next(0.008, q, 0.008, Vec2(0.2, 0));  // pushing
  planner.next(0.012, q, 0.012, Vec2(0.2, 0));
  planner.next(0.016, q, 0.016, Vec2(0.001, 0));  // too slow to count
  EXPECT_FALSE(planner.status().in_drive_region);
  EXPECT_EQ(planner.status().drive_exits, 1);
  EXPECT_NEAR(planner.status().drive_fraction, 1.0 / 3.0, 1e-12);
}

TEST(Planner, FailsWithAReasonAndStops) {
  DriveLoop loop(0.0);
  Planner planner(loop.p, settings());
  EXPECT_FALSE(planner.setGoal(0, loop.odom(), {std::nan(""), 0.0, 0.0}));
  EXPECT_EQ(planner.status().state, PlannerStatus::State::kFailed);
  EXPECT_NE(planner.status().reason.find("not finite"), std::string::npos);
  EXPECT_FALSE(planner.setPath(0, loop.odom(), {{1, 1, 0}}));
  EXPECT_NE(planner.status().reason.find("fewer than two"), std::string::npos);
  EXPECT_FALSE(planner.setPath(0, loop.odom(), {{0, 0, 0}, {std::nan(""), 0, 0}, {2, 0, 0}}));
  EXPECT_EQ(planner.status().reason, "pose 1: its position is not finite");
  EXPECT_FALSE(planner.setPath(0, loop.odom(), {{0, 0, 0}, {1, 0, 0}, {2, 0, std::nan("")}}));
  EXPECT_EQ(planner.status().reason, "pose 2: its heading is not finite");
  EXPECT_FALSE(planner.setPlan(0, loop.odom(), {{0, 0}, {1, std::nan("")}}));
  EXPECT_EQ(planner.status().reason, "pose 1: its position is not finite");
  // Stale odometry stops a drive.
  ASSERT_TRUE(planner.setGoal(0, loop.odom(), {-3.0, 0.0, 0.0}));
  EXPECT_GT(planner.next(0.1, loop.odom(), 0.1, Vec2::Zero()).v.norm(), 0.0);
  EXPECT_EQ(planner.next(1.0, loop.odom(), 0.1, Vec2::Zero()).v, Vec2::Zero());
  EXPECT_EQ(planner.status().state, PlannerStatus::State::kFailed);
  EXPECT_NE(planner.status().reason.find("odometry stale"), std::string::npos);
  // A new goal preempts a failed or driving one.
  EXPECT_TRUE(planner.setGoal(1.0, loop.odom(), {2.0, 0.0, 0.0}));
  EXPECT_EQ(planner.status().state, PlannerStatus::State::kDriving);
}

// A refused goal or path fails with none of the figures of the goal driven before it (a new
// user read a refused path's status with the last goal's distance, path error and replans).
// A failure while driving keeps them: they say where it failed.
TEST(Planner, ARefusalCarriesNoFiguresOfTheGoalBefore) {
  DriveLoop loop(0.0);
  Planner planner(loop.p, settings());
  ASSERT_TRUE(planner.setGoal(0, loop.odom(), {-3.0, 1.0, 1.0}));
  loop.run(planner, 3.0);
  ASSERT_EQ(planner.status().state, PlannerStatus::State::kDriving);
  ASSERT_GT(planner.status().replans, 0);
  ASSERT_GT(planner.status().distance_to_goal, 0.5);
  ASSERT_GT(planner.status().path_error, 0.0);
  ASSERT_GT(std::abs(planner.status().yaw_error), 0.0);
  EXPECT_FALSE(planner.setPath(0, loop.odom(), {{1, 1, 0}}));
  const PlannerStatus refused = planner.status();
  EXPECT_EQ(refused.state, PlannerStatus::State::kFailed);
  EXPECT_EQ(refused.reason, "the path has fewer than two distinct poses");
  EXPECT_EQ(refused.distance_to_goal, 0.0);
  EXPECT_EQ(refused.path_error, 0.0);
  EXPECT_EQ(refused.yaw_error, 0.0);
  EXPECT_EQ(refused.replans, 0);
  EXPECT_EQ(refused.drive_fraction, 1.0);
  EXPECT_EQ(refused.drive_exits, 0);
  EXPECT_EQ(planner.next(loop.t, loop.odom(), loop.t, Vec2::Zero()).v, Vec2::Zero());
  // A goal the planner refuses, the same. (A goal taken says its distance at once.)
  ASSERT_TRUE(planner.setGoal(loop.t, loop.odom(), {-3.0, 1.0, 0.0}));
  EXPECT_NEAR(planner.status().distance_to_goal, (loop.odom().p() - Vec2(-3, 1)).norm(), 1e-12);
  loop.run(planner, 1.0);
  ASSERT_GT(planner.status().distance_to_goal, 0.5);
  EXPECT_FALSE(planner.setGoal(loop.t, loop.odom(), {std::nan(""), 0.0, 0.0}));
  EXPECT_EQ(planner.status().distance_to_goal, 0.0);
  EXPECT_EQ(planner.status().replans, 0);
  // Stale odometry while driving: failed where it was.
  ASSERT_TRUE(planner.setGoal(loop.t, loop.odom(), {-3.0, 1.0, 0.0}));
  loop.run(planner, 1.0);
  const PlannerStatus driving = planner.status();
  ASSERT_GT(driving.replans, 0);
  planner.next(loop.t + 1.0, loop.odom(), loop.t, Vec2::Zero());
  EXPECT_EQ(planner.status().state, PlannerStatus::State::kFailed);
  EXPECT_NEAR(planner.status().distance_to_goal, driving.distance_to_goal, 0.05);
  EXPECT_EQ(planner.status().replans, driving.replans);
}

// planner_node plans in its callback: a plan that took longer than the odometry's timeout has
// its first period late, with the odometry that came meanwhile still queued behind it. That
// period starts the plan's clock and is not judged by the odometry; the next one is.
TEST(Planner, APlanReadyAfterTheOdometryTimeoutStartsWhenReady) {
  for (const auto strategy : {PlannerSettings::Strategy::kA, PlannerSettings::Strategy::kB}) {
    SCOPED_TRACE(toString(strategy));
    DriveLoop loop(0.0);
    const PlannerSettings s = settings(strategy);
    const double late = s.odom_timeout + 1.0;
    const Pose2 goal{-3.0, 0.0, 0.0};
    Planner slow(loop.p, s), fast(loop.p, s);
    ASSERT_TRUE(slow.setGoal(0, loop.odom(), goal)) << slow.status().reason;
    ASSERT_TRUE(fast.setGoal(late, loop.odom(), goal));
    // The first period, the odometry last seen before the planning: driving, at the plan's
    // start.
    const Setpoint a = slow.next(late, loop.odom(), 0.0, Vec2::Zero());
    EXPECT_EQ(slow.status().state, PlannerStatus::State::kDriving) << slow.status().reason;
    const Setpoint b = fast.next(late, loop.odom(), late, Vec2::Zero());
    EXPECT_EQ(a.v, b.v);
    EXPECT_EQ(a.wp, b.wp);
    // Later on, both at the same point of their plans, and moving.
    const double t = late + 0.5;
    const Setpoint c = slow.next(t, loop.odom(), t, Vec2::Zero());
    EXPECT_EQ(c.v, fast.next(t, loop.odom(), t, Vec2::Zero()).v);
    EXPECT_GT(c.v.norm(), 0.0);
    // The odometry still not come by the second period: stale, as ever.
    ASSERT_TRUE(slow.setGoal(0, loop.odom(), goal));
    slow.next(late, loop.odom(), 0.0, Vec2::Zero());
    EXPECT_EQ(slow.next(late + 0.004, loop.odom(), 0.0, Vec2::Zero()).v, Vec2::Zero());
    EXPECT_NE(slow.status().reason.find("odometry stale"), std::string::npos);
    // Within the timeout the plan's clock runs from the request, as before.
    ASSERT_TRUE(slow.setGoal(0, loop.odom(), goal));
    ASSERT_TRUE(fast.setGoal(0, loop.odom(), goal));
    fast.next(0.0, loop.odom(), 0.0, Vec2::Zero());
    const double soon = 0.5 * s.odom_timeout;
    EXPECT_EQ(slow.next(soon, loop.odom(), soon, Vec2::Zero()).v,
              fast.next(soon, loop.odom(), soon, Vec2::Zero()).v);
    EXPECT_GT(fast.next(soon, loop.odom(), soon, Vec2::Zero()).v.norm(), 0.0);
  }
}

double polylineLength(const std::vector<Vec2>& line) {
  double length = 0.0;
  for (size_t i = 1; i < line.size(); ++i) length += (line[i] - line[i - 1]).norm();
  return length;
}

// A path sent again while it is driven (a global planner's replan, a user publishing it twice)
// starts behind the robot: the robot goes on along it from where it is and at its speed, the
// plan no longer than the rest of the path and arriving in about the time the rest takes. (Strategy
// B joined the path's start by a biarc: behind the robot, nearly parallel to its heading, the
// biarc's joint lay far away and the plan was a loop of hundreds of metres back to the start.)
TEST(Planner, APathSentAgainWhileDrivenGoesOnFromWhereTheRobotIs) {
  for (const auto strategy : {PlannerSettings::Strategy::kA, PlannerSettings::Strategy::kB}) {
    SCOPED_TRACE(toString(strategy));
    DriveLoop loop(kPi);  // pulling along +x
    Planner planner(loop.p, settings(strategy));
    const std::vector<Pose2> path = {{0, 0, 0}, {2, 0, 0}, {4, 1, 0.5}};
    ASSERT_TRUE(planner.setPath(0, loop.odom(), path)) << planner.status().reason;
    const double whole = polylineLength(planner.plannedPath());
    loop.run(planner, 3.0);  // under way at 0.3 m/s, about 0.75 m along
    ASSERT_EQ(planner.status().state, PlannerStatus::State::kDriving);
    const double along = loop.odom().p().x();
    ASSERT_GT(along, 0.5);
    const double t_again = loop.t, speed = loop.speed();
    ASSERT_GT(speed, 0.29);
    ASSERT_TRUE(planner.setPath(loop.t, loop.odom(), path, loop.core.odometry().velocity()))
        << planner.status().reason;
    EXPECT_LT(polylineLength(planner.plannedPath()), whole - along + 0.1);
    const size_t sent = loop.setpoint_speeds.size();
    EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
    // It goes on at its speed: no braking to start the plan from rest (the first 0.5 s).
    EXPECT_GT(*std::min_element(loop.setpoint_speeds.begin() + sent,
                                loop.setpoint_speeds.begin() + sent + 125),
              0.95 * speed);
    EXPECT_LT((loop.robot.p() - Vec2(4, 1)).norm(), 0.1);
    EXPECT_LT(loop.t - t_again, (whole - along) / 0.3 + 2.0);  // the rest at 0.3 m/s, ramps
    EXPECT_GE(loop.pullFraction(), 0.9);
  }
  // Strategy B from a robot on the path whose drive direction is 0.3 deg off the path's: the
  // plan was a loop of 946 m; now the rest of the path and the join.
  Planner b(test::moby(), settings(PlannerSettings::Strategy::kB));
  const Configuration q = Configuration::fromPose(0.75, 0.003, 0, kPi + 0.005, -kPi / 2);
  ASSERT_TRUE(b.setPath(0, q, {{0, 0, 0}, {2, 0, 0}, {4, 1, 0.5}})) << b.status().reason;
  EXPECT_LT(polylineLength(b.plannedPath()), 2.0 - 0.75 + 2.3 + 0.1);
  // A path whose start is behind the robot and which does not pass under it is joined at its
  // start, and refused where that is a loop longer than any return needs.
  const Configuration beside = Configuration::fromPose(2.0, 1.5, 0, kPi + 0.005, -kPi / 2);
  EXPECT_FALSE(b.setPath(0, beside, {{0, 0, 0}, {2, 0, 0}}));
  EXPECT_NE(b.status().reason.find("send a path that starts ahead of the robot"), std::string::npos)
      << b.status().reason;
}

// Poses are joined by biarcs. A pose 2 cm behind the one before it (a recorded path's jitter
// at a stop) facing 0.6 deg off its way put the biarc's joint 4 m to its side, and the plan was
// a loop of 12.5 m; facing exactly its way, no biarc exists. Both are refused naming the poses;
// a pose facing back where the path turns back is a U-turn and driven.
TEST(Planner, APosePuttingItsBiarcIntoALoopIsRefusedNamingIt) {
  for (const auto strategy : {PlannerSettings::Strategy::kA, PlannerSettings::Strategy::kB}) {
    SCOPED_TRACE(toString(strategy));
    DriveLoop loop(kPi);  // pulling along +x
    Planner planner(loop.p, settings(strategy));
    EXPECT_FALSE(
        planner.setPath(0, loop.odom(), {{0, 0, 0}, {2, 0, 0}, {1.98, 0, 0.01}, {4, 0, 0}}));
    EXPECT_EQ(planner.status().state, PlannerStatus::State::kFailed);
    EXPECT_NE(planner.status().reason.find("joining pose 1 at (2 m, 0 m) to pose 2 at (1.98 m, "
                                           "0 m) (in odom) takes a loop of 12.5 m (0.02 m "
                                           "apart): send poses that each lie ahead of the one "
                                           "before"),
              std::string::npos)
        << planner.status().reason;
    EXPECT_FALSE(planner.setPath(0, loop.odom(), {{0, 0, 0}, {2, 0, 0}, {1.98, 0, 0}, {4, 0, 0}}));
    EXPECT_NE(planner.status().reason.find("no biarc joins pose 1 at (2 m, 0 m) to pose 2"),
              std::string::npos)
        << planner.status().reason;
    // Two poses facing against the way from one to the other: the orientations are tangents.
    EXPECT_FALSE(planner.setPath(0, loop.odom(), {{0, 0, kPi}, {3, 0, kPi}}));
    EXPECT_EQ(planner.status().reason,
              "no biarc joins pose 0 at (0 m, 0 m) to pose 1 at (3 m, 0 m) (in odom): they face "
              "the same way and the second does not lie ahead of the first; a path's "
              "orientations are its tangents, each pose facing along it to the next, not "
              "headings to turn to (send a goal for that)");
    // "Drive 3 m, then face back": the second faces back along their line, where the biarc's
    // joint falls on a pose.
    for (const double x : {3.0, -3.0}) {
      EXPECT_FALSE(planner.setPath(0, loop.odom(), {{0, 0, 0}, {x, 0, kPi}}));
      EXPECT_NE(planner.status().reason.find("(in odom): the second faces back along the line "
                                             "between them; a path's orientations are its "
                                             "tangents"),
                std::string::npos)
          << planner.status().reason;
    }
    // A repeated pose (within 1 cm) is left out, and counts in the poses' numbers.
    EXPECT_FALSE(planner.setPath(
        0, loop.odom(), {{0, 0, 0}, {0.005, 0, 0}, {2, 0, 0}, {1.98, 0, 0.01}, {4, 0, 0}}));
    EXPECT_NE(planner.status().reason.find("joining pose 2 at (2 m, 0 m) to pose 3 at (1.98 m"),
              std::string::npos)
        << planner.status().reason;
    // The U-turn of radius 0.7 m is planned as it is: 2 m, a half circle, 2 m.
    ASSERT_TRUE(planner.setPath(
        0, loop.odom(), {{0, 0, 0}, {2, 0, 0}, {2.005, 0, 0}, {2, 1.4, kPi}, {0, 1.4, kPi}}))
        << planner.status().reason;
    EXPECT_NEAR(polylineLength(planner.plannedPath()), 4.0 + kPi * 0.7, 0.3);
    // A closes on it and arrives; B, open loop, ends off it and says why.
    const PlannerStatus::State end = loop.run(planner, 60);
    if (strategy == PlannerSettings::Strategy::kA) {
      EXPECT_EQ(end, PlannerStatus::State::kArrived) << planner.status().reason;
    } else {
      EXPECT_EQ(end, PlannerStatus::State::kFailed);
      EXPECT_NE(planner.status().reason.find("from the goal (tolerance 0.1 m): strategy B drives "
                                             "open loop, and its track (planned_path) ended 0.2"),
                std::string::npos)
          << planner.status().reason;
      std::printf("  B on the U-turn: %s\n", planner.status().reason.c_str());
    }
  }
}

// A path from the robot against its pull direction (a new user's first path, straight ahead of
// the chassis) or across it: strategy A turns on the tightest circle first and merges from
// there. Before, no biarc from the pull direction met the radius rule and A refused them ("no G1
// merge from the start pose into the reference meets the radius rule"), though a goal at the
// same end was reached.
TEST(Planner, StrategyATurnsFirstOntoAPathAgainstOrAcrossItsDriveDirection) {
  struct Case {
    const char* name;
    std::vector<Pose2> path;
  };
  const std::vector<Case> cases{{"against", {{0, 0, 0}, {3, 0, 0}}},
                                {"across", {{0, 0, kPi / 2}, {0, 3, kPi / 2}}},
                                {"against, from ahead", {{-1, 0, 0}, {2, 0, 0}}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    DriveLoop loop(0.0);  // pulling along -x
    Planner planner(loop.p, settings());
    ASSERT_TRUE(planner.setPath(0, loop.odom(), c.path)) << planner.status().reason;
    EXPECT_EQ(loop.run(planner, 90), PlannerStatus::State::kArrived) << planner.status().reason;
    const Vec2 end(c.path.back()[0], c.path.back()[1]);
    EXPECT_LT((loop.robot.p() - end).norm(), 0.1);
    EXPECT_GE(loop.pullFraction(), 0.9);
    std::printf("  %s: %5.1f s, %5.1f %% in pull, %.3f m off the end\n", c.name, loop.t,
                100 * loop.pullFraction(), (loop.robot.p() - end).norm());
  }
}

// A recorded path: 41 poses 5 cm apart with 5 mm of noise across, each facing the next. Its
// biarcs turn at radii of centimetres; refused naming the first such join and saying what to
// send (it said only "strategy A reference: an arc of radius 0.0405 m from (-3.47, 2.24) m
// breaks the radius rule"). Its positions alone are read as a route and driven.
TEST(Planner, ANoisyRecordedPathIsRefusedNamingItsPosesAndItsPositionsAreDriven) {
  for (const auto strategy : {PlannerSettings::Strategy::kA, PlannerSettings::Strategy::kB}) {
    SCOPED_TRACE(toString(strategy));
    DriveLoop loop(kPi);  // pulling along +x
    Planner planner(loop.p, settings(strategy));
    std::vector<Vec2> xy;
    for (int k = 0; k <= 40; ++k) xy.emplace_back(0.05 * k, k % 2 ? 0.005 : -0.005);
    std::vector<Pose2> poses;
    for (size_t k = 0; k < xy.size(); ++k) {
      const Vec2 d = xy[std::min(k + 1, xy.size() - 1)] - xy[k == xy.size() - 1 ? k - 1 : k];
      poses.push_back({xy[k].x(), xy[k].y(), std::atan2(d.y(), d.x())});
    }
    EXPECT_FALSE(planner.setPath(0, loop.odom(), poses));
    EXPECT_NE(
        planner.status().reason.find("joining pose 0 at (0 m, -0.005 m) to pose 1 at (0.05 m, "
                                     "0.005 m) (in odom) takes an arc of radius 0.0"),
        std::string::npos)
        << planner.status().reason;
    EXPECT_NE(planner.status().reason.find(
                  "under the radius rule's 0.56 m: the orientations turn tighter than the robot "
                  "may (a recorded path's noise?); send the path smoothed, or its positions alone"),
              std::string::npos)
        << planner.status().reason;
    ASSERT_TRUE(planner.setPlan(0, loop.odom(), xy)) << planner.status().reason;
    EXPECT_EQ(loop.run(planner, 30), PlannerStatus::State::kArrived) << planner.status().reason;
    EXPECT_LT((loop.robot.p() - xy.back()).norm(), 0.1);
  }
}

// Strategy B joins a path sent while driving on the nearest stretch running its way: not on a
// leg passing the robot the other way, though nearer. A path sent again at its end: arrived.
TEST(Planner, StrategyBJoinsAPathWhereItRunsTheRobotsWay) {
  PlannerSettings s = settings(PlannerSettings::Strategy::kB);
  s.lookahead = 2.0;
  Planner b(test::moby(), s);
  // Out along y = 0, a U-turn of radius 1 m, back along y = 2; the robot at y = 1.1 drives
  // along +x, 0.9 m from the way back.
  const std::vector<Pose2> path = {{0, 0, 0}, {4, 0, 0}, {4, 2, kPi}, {0, 2, kPi}};
  const Configuration q = Configuration::fromPose(0.75, 1.1, 0, kPi, -kPi / 2);
  ASSERT_TRUE(b.setPath(0, q, path)) << b.status().reason;
  const std::vector<Vec2> plan = b.plannedPath();
  double x_max = -1e9;
  for (const Vec2& x : plan) x_max = std::max(x_max, x.x());
  EXPECT_GT(x_max, 4.5);  // through the U-turn
  EXPECT_LT((plan.back() - Vec2(0, 2)).norm(), 0.5);
  // At the path's end (within the tolerance): nothing to drive, arrived.
  const Configuration end = Configuration::fromPose(0.05, 2.0, 0, 0.0, -kPi / 2);
  ASSERT_TRUE(b.setPath(1.0, end, path)) << b.status().reason;
  b.next(1.004, end, 1.004, Vec2::Zero());
  EXPECT_EQ(b.status().state, PlannerStatus::State::kArrived) << b.status().reason;
  // A loop from the robot back to it is driven, not arrived at.
  const Configuration start = Configuration::fromPose(0.0, 0.0, 0, kPi, -kPi / 2);
  ASSERT_TRUE(b.setPath(2.0, start, {{0, 0, 0}, {4, 0, 0}, {4, 2, kPi}, {0, 2, kPi}, {0, 0, 0}}))
      << b.status().reason;
  b.next(2.004, start, 2.004, Vec2::Zero());
  EXPECT_EQ(b.status().state, PlannerStatus::State::kDriving) << b.status().reason;
  EXPECT_GT(polylineLength(b.plannedPath()), 10.0);
  // A path running the robot's way from 0.25 m beside it and 0.39 m ahead: the join is too
  // tight, and the message says what to change (it said "too tight for this one here"); from
  // 2 m ahead it is joined.
  EXPECT_FALSE(b.setPath(3.0, start, {{0.39, 0.25, 0}, {3, 0.25, 0}}));
  EXPECT_NE(b.status().reason.find("which need more room: send a path that starts farther ahead "
                                   "of the robot; strategy A turns onto it first"),
            std::string::npos)
      << b.status().reason;
  EXPECT_TRUE(b.setPath(3.0, start, {{2, 0.25, 0}, {4, 0.25, 0}})) << b.status().reason;
}

TEST(Planner, AtTheGoalOnlyThePlatformTurns) {
  DriveLoop loop(0.0);
  Planner planner(loop.p, settings());
  ASSERT_TRUE(planner.setGoal(0, loop.odom(), {0.05, 0.0, 1.0}));
  EXPECT_EQ(loop.run(planner, 20), PlannerStatus::State::kArrived) << planner.status().reason;
  EXPECT_LT(loop.robot.p().norm(), 0.1);
  EXPECT_LT(std::abs(wrapAngle(loop.robot.q[kThetaP] - 1.0)), 0.1);
}

// With dynamic_limits the plans are timed within the dynamic bounds of the robot with the payload
// the drive assumes: after a payload high up the next plan is slower on the same arc (the outer
// wheel's friction with the load transfer); a payload the parameter set refuses leaves the robot
// as it was; without dynamic_limits the payload changes nothing.
class Payload : public ::testing::TestWithParam<PlannerSettings::Strategy> {};

TEST_P(Payload, TheNextPlanIsTimedWithThePayloadTheDriveAssumes) {
  PlannerSettings s = settings(GetParam());
  s.limits.v_max = 1.5;  // config/scenarios/arcs_loaded.yaml's
  s.limits.a_max = 1.0;
  s.dynamics.enabled = true;
  // 1 m straight, then a left arc of radius 1.2 m turning 2.5 rad, pulling along +x.
  const double r = 1.2, turn = 2.5;
  const std::vector<Pose2> poses{
      {0, 0, 0},
      {1, 0, 0},
      {1 + r * std::sin(turn / 2), r * (1 - std::cos(turn / 2)), turn / 2},
      {1 + r * std::sin(turn), r * (1 - std::cos(turn)), turn}};
  const RobotParams bare = test::otbot1();
  // The fastest setpoint on the arc's middle third (1.5 to 2.5 s of arc at about 1.4 m/s after
  // the line's 1.4 s): where the speed is the arc's limit.
  auto onTheArc = [&](Planner& planner) {
    DriveLoop loop(kPi, bare);  // the robot's kinematics: the payload does not change them
    EXPECT_TRUE(planner.setPath(0, loop.odom(), poses)) << planner.status().reason;
    loop.run(planner, 60);
    const auto& v = loop.setpoint_speeds;
    const size_t from = static_cast<size_t>(2.4 / kDt), to = static_cast<size_t>(3.4 / kDt);
    EXPECT_GT(v.size(), to);
    return *std::max_element(v.begin() + from, v.begin() + std::min(to, v.size()));
  };
  Planner planner(bare, s);
  const double unloaded = onTheArc(planner);
  EXPECT_FALSE(
      planner.followPayload(bare.payload_mass, bare.payload_x, bare.payload_y, bare.h_payload))
      << "the parameter set's, planned with already";
  const RobotParams l = test::otbot1Loaded();
  EXPECT_TRUE(planner.followPayload(l.payload_mass, l.payload_x, l.payload_y, l.h_payload));
  EXPECT_EQ(planner.robot().payload_mass, l.payload_mass);
  EXPECT_FALSE(planner.followPayload(l.payload_mass, l.payload_x, l.payload_y, l.h_payload));
  const double loaded = onTheArc(planner);
  EXPECT_LT(loaded, unloaded - 0.1) << "slower on the arc with the payload high up";
  EXPECT_THROW(planner.followPayload(-1.0, 0.0, 0.0, 0.5), config::Error);
  EXPECT_EQ(planner.robot().payload_mass, l.payload_mass) << "a refused payload changes nothing";
  s.dynamics.enabled = false;
  Planner kinematic(bare, s);
  const double before = onTheArc(kinematic);
  EXPECT_NEAR(before, 1.5, 1e-9);
  kinematic.followPayload(l.payload_mass, l.payload_x, l.payload_y, l.h_payload);
  EXPECT_NEAR(onTheArc(kinematic), before, 1e-12);
  std::cout << "on the arc: " << unloaded << " m/s bare, " << loaded << " m/s loaded, " << before
            << " m/s with the trapezoid\n";
}

INSTANTIATE_TEST_SUITE_P(Planner, Payload,
                         ::testing::Values(PlannerSettings::Strategy::kA,
                                           PlannerSettings::Strategy::kB),
                         [](const auto& info) { return std::string(toString(info.param)); });

TEST(Planner, BadSettingsAreRefusedByName) {
  for (const auto& [edit, name] :
       std::vector<std::pair<std::function<void(PlannerSettings&)>, std::string>>{
           {[](PlannerSettings& s) { s.xy_tolerance = -1; }, "xy_tolerance"},
           {[](PlannerSettings& s) { s.gamma_offset_max = 0; }, "gamma_offset_max"},
           {[](PlannerSettings& s) { s.gamma_offset_max = kPi / 2; }, "gamma_offset_max"},
           {[](PlannerSettings& s) { s.moving_speed = std::nan(""); }, "moving_speed"},
           {[](PlannerSettings& s) { s.dynamics.traction_use = 1.5; },
            "planner: 'dynamic_traction_use_max'"}}) {
    PlannerSettings s;
    edit(s);
    try {
      Planner(test::moby(), s);
      ADD_FAILURE() << name;
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace odd
