// The ROS-free logic behind planner_node, markers_node and the robot description: the URDF parses
// with Debian's urdfdom and puts every joint where docs/design.md#model-conventions says; the
// marker shapes sit in the right half-planes with the right colours; the planner drives a kinematic
// robot to goals with both strategies, turns the platform, and fails with a reason.
#include <gtest/gtest.h>

#include <cmath>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include "offset_diff_drive/markers.h"
#include "offset_diff_drive/planner.h"
#include "offset_diff_drive/robot_description.h"
#include "test_fixtures.h"

namespace odd {
namespace {

constexpr double kUrdfTolerance = 1e-8;  // [m], [kg]: the URDF prints 9 significant digits

// ------------------------------------------------------------------------------------------
// Robot description

struct Urdf : ::testing::Test {
  RobotParams p = test::moby();
  urdf::ModelInterfaceSharedPtr model;
  void SetUp() override {
    p.payload_mass = 5.0;
    p.payload_x = 0.1;
    model = urdf::parseURDF(robotDescription(p));
    ASSERT_TRUE(model) << "urdfdom refused the description";
  }
  urdf::JointConstSharedPtr joint(const char* name) {
    auto j = model->getJoint(name);
    EXPECT_TRUE(j) << name;
    return j;
  }
};

TEST_F(Urdf, ParsesWithTheJointsDriveNodePublishes) {
  for (const char* n : {kLeftWheelJoint, kRightWheelJoint, kPlatformJoint, kCasterSwivelJoint,
                        kCasterWheelJoint}) {
    ASSERT_TRUE(joint(n));
    EXPECT_EQ(joint(n)->type, urdf::Joint::CONTINUOUS) << n;
  }
  EXPECT_EQ(model->getRoot()->name, "base_link");
  EXPECT_EQ(joint(kPlatformJoint)->child_link_name, kChassisFrame);
}

TEST_F(Urdf, TheJointsAreWhereTheParametersSay) {
  const auto l = joint(kLeftWheelJoint)->parent_to_joint_origin_transform.position;
  const auto r = joint(kRightWheelJoint)->parent_to_joint_origin_transform.position;
  EXPECT_NEAR(l.x, -p.d1, kUrdfTolerance);  // W = p - d1 e1
  EXPECT_NEAR(l.y, p.d2 / 2, kUrdfTolerance);
  EXPECT_NEAR(l.z, p.R, kUrdfTolerance);
  EXPECT_NEAR(r.y, -p.d2 / 2, kUrdfTolerance);
  const auto c = joint(kCasterSwivelJoint)->parent_to_joint_origin_transform.position;
  EXPECT_NEAR(c.x, p.d4, kUrdfTolerance);  // C = p + d4 e1
  EXPECT_NEAR(c.y, 0.0, kUrdfTolerance);
  // The caster wheel sits at C + d3 f with f = (sin beta, -cos beta) in the chassis frame: the
  // wheel joint's offset in the fork frame, turned by beta about the swivel's axis.
  const auto k = joint(kCasterWheelJoint)->parent_to_joint_origin_transform.position;
  const auto ax = joint(kCasterSwivelJoint)->axis;
  ASSERT_NEAR(ax.z, 1.0, 0.0);
  for (double beta : {-kPi / 2, 0.0, 0.7, 2.5}) {
    const Vec2 kc = Vec2(c.x, c.y) + rotate(Vec2(k.x, k.y), beta);
    const Vec2 expected = Vec2(p.d4, 0) + p.d3 * casterFork(0.0, beta);
    EXPECT_NEAR((kc - expected).norm(), 0.0, kUrdfTolerance) << beta;
  }
  // The ground contacts are at z = 0: wheel centres R up, the caster wheel's centre Rc up.
  EXPECT_NEAR(c.z + k.z, p.Rc, kUrdfTolerance);
}

TEST_F(Urdf, TheJointSignsFollowTheConventions) {
  // platform_joint: the chassis' yaw in base_link is theta_c - theta_p = -phi.
  const auto a = joint(kPlatformJoint)->axis;
  EXPECT_EQ(a.z, -1.0);
  // A positive wheel angle moves the contact point (0, 0, -R) from the centre backwards (-x)
  // about the parsed axis, so the wheel rolls the robot along +e1, as alpha_L and alpha_R do:
  // its velocity for a unit rate is axis x (0, 0, -R).
  for (const char* n : {kLeftWheelJoint, kRightWheelJoint}) {
    const auto w = joint(n)->axis;
    const Eigen::Vector3d contact_velocity =
        Eigen::Vector3d(w.x, w.y, w.z).cross(Eigen::Vector3d(0, 0, -p.R));
    EXPECT_NEAR(contact_velocity.x(), -p.R, kUrdfTolerance) << n;
    EXPECT_NEAR(contact_velocity.y(), 0.0, kUrdfTolerance) << n;
  }
  // Likewise the caster wheel's contact (0, 0, -Rc) moves along -f = +y of the fork frame, so
  // a positive alpha_c rolls it along f, as Rc alpha_c_dot = K_dot . f says.
  const auto cw = joint(kCasterWheelJoint)->axis;
  const Eigen::Vector3d caster_contact =
      Eigen::Vector3d(cw.x, cw.y, cw.z).cross(Eigen::Vector3d(0, 0, -p.Rc));
  EXPECT_NEAR(caster_contact.y(), p.Rc, kUrdfTolerance);
}

TEST_F(Urdf, MassesAndInertiasAreTheParameterSets) {
  double total = 0;
  std::vector<urdf::LinkSharedPtr> links;
  model->getLinks(links);
  for (const auto& l : links) {
    if (l->inertial) total += l->inertial->mass;
  }
  EXPECT_NEAR(total, p.totalMass(), kUrdfTolerance);
  EXPECT_FALSE(model->getLink("base_link")->inertial);  // KDL wants a root without inertia
  EXPECT_NEAR(model->getLink("platform")->inertial->izz, p.I_p, kUrdfTolerance);
  EXPECT_NEAR(model->getLink(kChassisFrame)->inertial->izz, p.I_b, kUrdfTolerance);
  EXPECT_NEAR(model->getLink(kChassisFrame)->inertial->origin.position.x, p.x_g, kUrdfTolerance);
  EXPECT_NEAR(model->getLink("left_wheel")->inertial->iyy, p.I_w_ax, kUrdfTolerance);
  EXPECT_NEAR(model->getLink("caster_wheel")->inertial->ixx, p.I_cw_ax, kUrdfTolerance);
  EXPECT_TRUE(model->getLink("payload"));
}

// ------------------------------------------------------------------------------------------
// Markers

const viz::Shape& shape(const std::vector<viz::Shape>& shapes, const std::string& ns) {
  for (const viz::Shape& s : shapes) {
    if (s.ns == ns) return s;
  }
  ADD_FAILURE() << "no shape " << ns;
  static viz::Shape none;
  return none;
}

TEST(Markers, TheRegionsLieOnTheirSidesOfTheNeutralLine) {
  const RobotParams p = test::moby();
  viz::ChassisView v;
  const auto shapes = viz::chassisShapes(p, CompensationRegion(), v);
  for (const viz::Point& q : shape(shapes, "push_region").points) EXPECT_GE(q.x, -1e-12);
  for (const viz::Point& q : shape(shapes, "pull_region").points) EXPECT_LE(q.x, 1e-12);
  EXPECT_EQ(shape(shapes, "push_region").frame, kChassisFrame);
  EXPECT_EQ(shape(shapes, "push_region").colour.g, viz::kPushColour.g);
  EXPECT_EQ(shape(shapes, "pull_region").colour.r, viz::kPullColour.r);
  // Stable namespaces: the same list every time.
  v.speed_in = 0.3;
  v.compensation_enabled = true;
  const auto again = viz::chassisShapes(p, CompensationRegion(), v);
  ASSERT_EQ(again.size(), shapes.size());
  for (size_t i = 0; i < shapes.size(); ++i) EXPECT_EQ(again[i].ns, shapes[i].ns);
}

TEST(Markers, TheArrowsPointAtTheirGammasAndTheCompensationWedgeHugsPurePull) {
  const RobotParams p = test::moby();
  viz::ChassisView v;
  v.gamma_out = 2.5;
  v.speed_out = 0.4;
  v.speed_in = 0.4;
  v.compensation_enabled = true;
  CompensationBand band;
  band.offset_min = -deg2rad(25);
  band.offset_max = deg2rad(25);
  const auto shapes = viz::chassisShapes(p, CompensationRegion({band}), v);
  const viz::Shape& out = shape(shapes, "velocity_output");
  ASSERT_EQ(out.points.size(), 2u);
  EXPECT_NEAR(std::atan2(out.points[1].y, out.points[1].x), 2.5, 1e-12);
  EXPECT_NEAR(std::hypot(out.points[1].x, out.points[1].y), viz::MarkerSettings{}.arrow_scale * 0.4,
              1e-12);
  const viz::Shape& comp = shape(shapes, "compensation_region");
  EXPECT_GT(comp.colour.a, 0.0f);
  for (const viz::Point& q : comp.points) {
    if (std::hypot(q.x, q.y) < 1e-9) continue;
    EXPECT_LE(std::abs(wrapAngle(std::atan2(q.y, q.x) - kPi)), deg2rad(25) + 1e-9);
  }
  v.compensation_enabled = false;
  EXPECT_EQ(shape(viz::chassisShapes(p, CompensationRegion({band}), v), "compensation_region")
                .colour.a,
            0.0f);
}

TEST(Markers, TheCasterIsGreenTrailingAndRedLeading) {
  // Pulling (the velocity along -e1), the caster trails at beta = +pi/2 and leads at -pi/2.
  EXPECT_TRUE(viz::casterTrails(kPi / 2, kPi));
  EXPECT_FALSE(viz::casterTrails(-kPi / 2, kPi));
  EXPECT_TRUE(viz::casterTrails(-kPi / 2, 0.0));  // pushing
  const RobotParams p = test::moby();
  viz::ChassisView v;
  v.beta = -kPi / 2;
  v.gamma_measured = kPi;
  const auto shapes = viz::chassisShapes(p, CompensationRegion(), v);
  EXPECT_EQ(shape(shapes, "caster_wheel").colour.r, viz::kLeading.r);
  const viz::Point k = shape(shapes, "caster_wheel").points.at(0);
  EXPECT_NEAR(k.x, p.d4 - p.d3, 1e-12);  // f = (sin b, -cos b) = (-1, 0) at beta = -pi/2
  EXPECT_NEAR(k.y, 0.0, 1e-12);
}

TEST(Markers, TheSupportTriangleTurnsRedWhenTheRobotWouldTip) {
  RobotParams p = test::moby();
  viz::ChassisView v;
  const auto ok = viz::chassisShapes(p, CompensationRegion(), v);
  EXPECT_GT(shape(ok, "support_triangle").colour.g, 0.5f);
  EXPECT_EQ(shape(ok, "support_triangle").frame, "base_link");
  p.payload_mass = 400.0;  // far out on the platform's side
  p.payload_y = 1.0;
  const auto tips = viz::chassisShapes(p, CompensationRegion(), v);
  EXPECT_GT(shape(tips, "support_triangle").colour.r, 0.8f);
  EXPECT_LT(shape(tips, "support_triangle").colour.g, 0.2f);
}

// ------------------------------------------------------------------------------------------
// Planner, closed on a kinematic robot with drive_node's compensation (the whole pull region)

struct PlannerLoop {
  RobotParams p = test::moby();
  Configuration q;
  double t = 0;
  CompensationSettings comp;
  PlannerLoop() {
    q = Configuration::fromPose(0, 0, 0, kPi, kPi / 2);  // pulling is along +x
    comp.enabled = true;
  }
  /// Runs until the planner leaves driving or `seconds` pass; returns the final state.
  PlannerStatus::State run(Planner& planner, double seconds) {
    Vec2 v = Vec2::Zero();
    const double dt = 0.004;
    for (int i = 0; i < static_cast<int>(seconds / dt); ++i) {
      const Setpoint sp = planner.next(t, q, t, v);
      if (planner.status().state != PlannerStatus::State::kDriving) break;
      const Compensated c = compensate(comp, p.d1, q.thetaC(), sp.v, sp.omega);
      const LimitedTwist l = limitTwist(p, q.thetaC(), Vector3(c.v.x(), c.v.y(), sp.wp));
      const Vec2 p0 = q.p();
      q = stepAxes(p, q, l.axis_rates, dt);
      v = (q.p() - p0) / dt;
      t += dt;
    }
    return planner.status().state;
  }
};

PlannerSettings settings(PlannerSettings::Strategy s) {
  PlannerSettings ps;
  ps.strategy = s;
  return ps;
}

TEST(Planner, StrategyADrivesToAGoalAndTurnsThePlatform) {
  PlannerLoop loop;
  Planner planner(loop.p, settings(PlannerSettings::Strategy::kA));
  ASSERT_TRUE(planner.setGoal(0, loop.q, {3.0, 1.0, 0.8}));
  EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
  EXPECT_LT((loop.q.p() - Vec2(3.0, 1.0)).norm(), 0.1);
  EXPECT_LT(std::abs(wrapAngle(loop.q.q[kThetaP] - 0.8)), 0.1);
  EXPECT_GT(planner.status().replans, 1);
  EXPECT_FALSE(planner.plannedPath().empty());
}

TEST(Planner, StrategyBDrivesToAGoalAlongItsAxleIcrPath) {
  PlannerLoop loop;
  Planner planner(loop.p, settings(PlannerSettings::Strategy::kB));
  ASSERT_TRUE(planner.setGoal(0, loop.q, {4.0, 0.8, 0.0}));
  EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
  EXPECT_LT((loop.q.p() - Vec2(4.0, 0.8)).norm(), 0.1);
}

TEST(Planner, FollowsAReferencePath) {
  PlannerLoop loop;
  Planner planner(loop.p, settings(PlannerSettings::Strategy::kA));
  ASSERT_TRUE(planner.setPath(0, loop.q, {{0, 0, 0}, {2, 0, 0}, {4, 1, 0.5}}));
  EXPECT_EQ(loop.run(planner, 60), PlannerStatus::State::kArrived) << planner.status().reason;
  EXPECT_LT((loop.q.p() - Vec2(4, 1)).norm(), 0.1);
}

TEST(Planner, FailsWithAReasonAndStops) {
  PlannerLoop loop;
  Planner planner(loop.p, settings(PlannerSettings::Strategy::kB));
  // Strategy B from a pull direction along +x to a goal right behind: no biarc within the
  // radius rule.
  EXPECT_FALSE(planner.setGoal(0, loop.q, {-0.3, 0.0, 0.0}));
  EXPECT_EQ(planner.status().state, PlannerStatus::State::kFailed);
  EXPECT_NE(planner.status().reason.find("no path"), std::string::npos) << planner.status().reason;
  // Stale odometry stops a drive.
  Planner a(loop.p, settings(PlannerSettings::Strategy::kA));
  ASSERT_TRUE(a.setGoal(0, loop.q, {3.0, 0.0, 0.0}));
  EXPECT_GT(a.next(0.1, loop.q, 0.1, Vec2::Zero()).v.norm(), 0.0);
  const Setpoint stopped = a.next(1.0, loop.q, 0.1, Vec2::Zero());
  EXPECT_EQ(stopped.v, Vec2::Zero());
  EXPECT_EQ(a.status().state, PlannerStatus::State::kFailed);
  EXPECT_NE(a.status().reason.find("odometry stale"), std::string::npos);
  // A new goal preempts a failed or driving one.
  EXPECT_TRUE(a.setGoal(1.0, loop.q, {2.0, 0.0, 0.0}));
  EXPECT_EQ(a.status().state, PlannerStatus::State::kDriving);
}

TEST(Planner, BadSettingsAreRefusedByName) {
  PlannerSettings s;
  s.xy_tolerance = -1;
  try {
    Planner(test::moby(), s);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("xy_tolerance"), std::string::npos);
  }
}

}  // namespace
}  // namespace odd
