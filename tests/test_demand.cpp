// What a motion asks of the robot (demand.h): at rest the static loads; every prediction affine
// in the accelerations, so that a blend of two is the prediction of the acceleration between;
// the largest share of a step that keeps the bounds (random states); refused bounds and input.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/config/error.h"
#include "offset_diff_drive/demand.h"
#include "test_fixtures.h"

namespace odd {
namespace {

using test::RandomStates;

DynamicBounds on() {
  DynamicBounds b;
  b.enabled = true;
  return b;
}

TEST(Demand, AtRestItIsTheStaticOne) {
  const RobotParams p = test::otbot1Loaded();
  const Configuration c = Configuration::fromPose(0, 0, 0.7, 0.2, -kPi / 2);
  const DynamicDemand d = predictDemand(p, c, Vector3::Zero(), Vector3::Zero());
  EXPECT_LT(d.torque.norm(), 1e-9);
  EXPECT_LT(d.traction_use_max, 1e-9);
  const std::array<double, 3> n = staticNormalLoads(p, c);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.normal[i], n[i], 1e-9);
  EXPECT_NEAR(d.margin, tipoverMargin(p, c), 1e-12);
}

TEST(Demand, ABlendIsThePredictionOfTheAccelerationBetween) {
  const RobotParams p = test::otbot1Loaded();
  RandomStates rnd(3);
  for (int n = 0; n < 200; ++n) {
    const Configuration c = rnd.configuration();
    const DemandAt at(p, c, rnd.vector3(10.0));
    const Vector3 a0 = rnd.vector3(50.0), a1 = rnd.vector3(50.0);
    const double s = rnd.uniform(-0.5, 1.5);
    const DemandAt::Prediction x = DemandAt::blend(at.predict(a0), at.predict(a1), s),
                               direct = at.predict(a0 + s * (a1 - a0));
    EXPECT_LT((x.u - direct.u).norm(), 1e-9 * (1.0 + direct.u.norm())) << n;
    EXPECT_LT((x.lambda - direct.lambda).norm(), 1e-9 * (1.0 + direct.lambda.norm())) << n;
    EXPECT_LT((x.support.zmp - direct.support.zmp).norm(), 1e-9) << n;
    EXPECT_LT((at.torques(a1) - at.predict(a1).u).norm(), 1e-12 * (1.0 + direct.u.norm()));
  }
}

// kOne solves the dynamics for each prediction, kMany evaluates their affine maps: the same
// predictions and demands, and both refuse a non-finite acceleration.
TEST(Demand, BothWaysOfPredictingAgree) {
  const RobotParams p = test::otbot1Loaded();
  RandomStates rnd(4);
  for (int n = 0; n < 200; ++n) {
    const Configuration c = rnd.configuration();
    const Vector3 nu = rnd.vector3(10.0), a = rnd.vector3(50.0);
    const DemandAt many(p, c, nu), one(p, c, nu, DemandAt::Predictions::kOne);
    const DemandAt::Prediction x = many.predict(a), y = one.predict(a);
    EXPECT_LT((x.u - y.u).norm(), 1e-9 * (1.0 + y.u.norm())) << n;
    EXPECT_LT((x.lambda - y.lambda).norm(), 1e-9 * (1.0 + y.lambda.norm())) << n;
    EXPECT_LT((x.support.zmp - y.support.zmp).norm(), 1e-12) << n;
    EXPECT_LT((many.torques(a) - one.torques(a)).norm(), 1e-9 * (1.0 + y.u.norm())) << n;
    const DynamicDemand dx = many.demand(x), dy = one.demand(y);
    EXPECT_NEAR(dx.margin, dy.margin, 1e-12) << n;
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(dx.normal[i], dy.normal[i], 1e-9 * (1.0 + std::abs(dy.normal[i])));
  }
  const Configuration c = rnd.configuration();
  const Vector3 nan(0.0, std::nan(""), 0.0);
  for (const DemandAt::Predictions how :
       {DemandAt::Predictions::kMany, DemandAt::Predictions::kOne}) {
    const DemandAt at(p, c, Vector3(1.0, 2.0, 0.0), how);
    EXPECT_THROW(at.predict(nan), std::invalid_argument);
    EXPECT_THROW(at.torques(nan), std::invalid_argument);
  }
}

// Which bounds a demand keeps, with a tolerance for rounding.
bool keeps(const DemandAt& at, const RobotParams& p, const DynamicDemand& d,
           const DynamicBounds& b) {
  const Vector3 t_max = b.torqueMax(p) * (1.0 + 1e-9);
  return (d.torque.cwiseAbs() - t_max).maxCoeff() <= 0.0 &&
         !(std::isfinite(d.traction_use_max) && d.traction_use_max > b.traction_use + 1e-9) &&
         !(d.margin < at.marginBound(b) - 1e-9);
}

TEST(Demand, TheLargestShareKeepsTheBoundsAndALittleMoreDoesNot) {
  const RobotParams p = test::otbot1Loaded();
  const DynamicBounds b = on();
  RandomStates rnd(17);
  int shared = 0, tight = 0;
  std::array<int, 4> by{};
  for (int n = 0; n < 4000; ++n) {
    const DemandAt at(p, rnd.configuration(), rnd.vector3(6.0));
    const DemandAt::Prediction from = at.predict(Vector3::Zero());
    if (at.crossed(at.demand(from), b) != DemandBound::kNone) continue;  // holding crosses
    const DemandAt::Prediction to = at.predict(rnd.vector3(400.0));
    const DemandAt::Share share = at.largestShare(from, to, b);
    ASSERT_GE(share.s, 0.0);
    ASSERT_LE(share.s, 1.0);
    EXPECT_TRUE(keeps(at, p, at.demand(DemandAt::blend(from, to, share.s)), b)) << n;
    if (share.s == 1.0) {
      EXPECT_EQ(share.acting, DemandBound::kNone);
      EXPECT_EQ(at.crossed(at.demand(to), b), DemandBound::kNone) << n;
      continue;
    }
    ++shared;
    ++by[static_cast<int>(share.acting)];
    if (!keeps(at, p, at.demand(DemandAt::blend(from, to, share.s + 1e-5)), b)) ++tight;
  }
  EXPECT_GT(shared, 300) << "the steps must reach the bounds often";
  EXPECT_EQ(by[static_cast<int>(DemandBound::kNone)], 0);
  for (const DemandBound k :
       {DemandBound::kTorque, DemandBound::kTraction, DemandBound::kTipover}) {
    EXPECT_GT(by[static_cast<int>(k)], 5) << "each bound decides some";
  }
  EXPECT_EQ(tight, shared) << "each share is the largest that keeps the bounds";
}

TEST(Demand, RefusesBadBoundsNamingTheNodeAndTheKey) {
  DynamicBounds b = on();
  EXPECT_NO_THROW(b.validate());
  b.torque_fraction = 0.0;
  EXPECT_THROW(b.validate(), config::Error);
  b = on();
  b.traction_use = 1.01;
  EXPECT_THROW(b.validate(), config::Error);
  b = on();
  b.margin = -0.001;
  EXPECT_THROW(b.validate(), config::Error);
  b.margin = std::nan("");
  try {
    b.validate("planner");
    ADD_FAILURE() << "NaN accepted";
  } catch (const config::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("planner: 'dynamic_margin_min'", 0), 0) << e.what();
  }
  const RobotParams p = test::otbot1();
  EXPECT_THROW(DemandAt(p, Configuration{}, Vector3(std::nan(""), 0, 0)), std::invalid_argument);
  EXPECT_THROW(predictDemand(p, Configuration{}, Vector3::Zero(), Vector3(0, INFINITY, 0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace odd
