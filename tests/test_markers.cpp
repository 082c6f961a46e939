// The shapes markers_node draws (markers.h): the regions on their sides of the neutral line, the
// arrows at their gammas, the compensation wedge around pure pull, the caster's and the support
// triangle's colours.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/markers.h"
#include "offset_diff_drive/robot_description.h"
#include "test_fixtures.h"

namespace odd {
namespace {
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

// Issue 19: the robot model was hidden under the region disc. The regions lie on the floor
// below the model's lowest body; the diagrams lie above its highest point (robotTop), with a
// payload too.
TEST(Markers, TheRegionsLieUnderTheRobotAndTheDiagramsAboveIt) {
  RobotParams p = test::moby();
  for (const double payload : {0.0, 5.0}) {
    p.payload_mass = payload;
    const double top = robotTop(p);
    EXPECT_GE(top, p.h_platform);
    if (payload > 0) {
      EXPECT_GT(top, p.h_payload);
    }
    for (const viz::Shape& s : viz::chassisShapes(p, CompensationRegion(), viz::ChassisView{})) {
      const bool floor = s.ns == "push_region" || s.ns == "pull_region" ||
                         s.ns == "neutral_line" || s.ns == "compensation_region";
      for (const viz::Point& q : s.points) {
        if (floor) {
          EXPECT_LT(q.z, 0.01) << s.ns;  // below the wheels' hubs and the chassis box
        } else {
          EXPECT_GT(q.z, top) << s.ns;
        }
      }
    }
  }
}

// Issue 19: RViz needed the README beside it. The text says the region, gamma_err, the
// compensation status, the acting limit and the bridge, and that the drive is disabled.
TEST(Markers, TheTextSaysWhatTheDriveIsDoing) {
  viz::ChassisView v;
  v.region_measured = Region::kPull;
  v.gamma_err = deg2rad(-3.14);
  v.compensation = CompensationStatus::kApplied;
  v.limit = "axis acceleration";
  v.bridge = "running";
  EXPECT_EQ(viz::statusText(v),
            "PULL  gamma_err -3.1 deg\ncompensation applied\nlimit axis acceleration\n"
            "bridge running");
  v.enabled = false;
  v.region_measured = Region::kNeutral;
  v.bridge = "";
  v.compensation = CompensationStatus::kOutsideRegion;
  const std::string t = viz::statusText(v);
  EXPECT_EQ(t.rfind("DISABLED\n", 0), 0u) << t;
  EXPECT_NE(t.find("at rest"), std::string::npos) << t;
  EXPECT_NE(t.find("bridge silent"), std::string::npos) << t;
  EXPECT_NE(t.find(toString(CompensationStatus::kOutsideRegion)), std::string::npos) << t;
  const auto shapes = viz::chassisShapes(test::moby(), CompensationRegion(), v);
  const viz::Shape& text = shape(shapes, "status_text");
  EXPECT_EQ(text.kind, viz::Shape::Kind::kText);
  EXPECT_EQ(text.text, t);
  EXPECT_EQ(text.frame, "base_link");
  ASSERT_EQ(text.points.size(), 1u);
  EXPECT_LT(text.points[0].y, -viz::MarkerSettings{}.region_radius);  // beside the disc
}

}  // namespace
}  // namespace odd
