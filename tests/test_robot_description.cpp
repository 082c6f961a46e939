// The robot description (robot_description.h): the URDF made from a parameter set parses with
// Debian's urdfdom, puts every joint where docs/design.md#model-conventions says with the signs
// the conventions give, and carries the parameter set's masses and inertias.
#include <gtest/gtest.h>

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include "offset_diff_drive/robot_description.h"
#include "test_fixtures.h"

namespace odd {
namespace {

constexpr double kUrdfTolerance = 1e-8;  // [m], [kg]: the URDF prints 9 significant digits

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

}  // namespace
}  // namespace odd
