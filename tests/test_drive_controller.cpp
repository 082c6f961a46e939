// One period of drive_node's logic (src/drive/drive_controller.cpp): eq. 25 on the measured
// heading, the timeout, the axes' and the body's speed and acceleration limits that say which
// acted, the open-loop odometry, enable and reset, the dynamic limiter in the step and a payload
// at run time, bad settings named.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "offset_diff_drive/drive/drive_controller.h"
#include "test_fixtures.h"

namespace odd::drive {
namespace {

constexpr double kPeriod = 0.004;         // [s]
constexpr double kRateTolerance = 1e-9;   // [rad/s]
constexpr double kRatioTolerance = 1e-9;  // [-]

struct DriveTest : ::testing::Test {
  RobotParams p = test::otbot1();
  DriveSettings s = DriveSettings::defaults(p);
  std::unique_ptr<DriveController> drive;
  void SetUp() override {
    s.accel_max = Vector3(1e6, 1e6, 1e6);  // no acceleration limit unless a test sets one
    drive = std::make_unique<DriveController>(p, s);
    drive->setEnabled(true);
    // The chassis at theta_c: theta_p = 0 and phi = -theta_c.
  }
  void placeChassis(double theta_c) {
    drive->odometry().update(0.0, 1, Vector3(0.0, 0.0, -theta_c), {});
  }
};

// A pull command 10 deg off the chassis' pure pull is turned by -k gamma_err (eq. 25) and
// inverse-kinematics gives the axis rates sent.
TEST_F(DriveTest, APullCommandWithAHeadingErrorIsCorrectedAsEq25Says) {
  placeChassis(kPi);  // e1 along -x: pulling is along +x
  const double err = deg2rad(10.0);
  drive->mux().setCmdVel(0.0, Vector3(0.5 * std::cos(err), 0.5 * std::sin(err), 0.0));
  const DriveStep d = drive->step(0.0);
  EXPECT_EQ(d.source, Source::kCmdVel);
  ASSERT_EQ(d.comp.status, CompensationStatus::kApplied);
  EXPECT_NEAR(d.comp.gamma_err, err, 1e-12);          // straight: gamma_goal = pi
  const Vec2 expected = 0.5 * unit(err - 2.0 * err);  // Rot(-k gamma_err), k = 2
  const Vector3 rates = axesFromTwist(p, kPi, Vector3(expected.x(), expected.y(), 0.0));
  EXPECT_NEAR((d.axis_rates - rates).norm(), 0.0, kRateTolerance);
  EXPECT_NEAR(d.comp.gamma_out, wrapAngle(kPi - err), 1e-12);
  EXPECT_TRUE(d.enable);
  // Outside the +-25 deg band the command passes unchanged.
  drive->mux().setCmdVel(0.01, Vector3(0.0, 0.5, 0.0));  // 90 deg off pull
  const DriveStep out = drive->step(0.01);
  EXPECT_EQ(out.comp.status, CompensationStatus::kOutsideRegion);
  EXPECT_NEAR((out.twist_out.head<2>() - Vec2(0.0, 0.5)).norm(), 0.0, 1e-12);
}

TEST_F(DriveTest, TheTimeoutBringsTheCommandToZero) {
  s.accel_max = Vector3(20, 20, 10);
  drive->reconfigure(s);
  placeChassis(0.0);
  drive->mux().setCmdVel(0.0, Vector3(0.3, 0.0, 0.0));
  double t = 0.0;
  for (; t < 0.5; t += kPeriod) drive->step(t);
  EXPECT_NEAR(drive->last().axis_rates[0], 3.0, kRateTolerance);
  for (; t < 1.2; t += kPeriod) drive->step(t);
  EXPECT_EQ(drive->last().source, Source::kNone);
  EXPECT_TRUE(drive->last().cmd_vel_timed_out);
  EXPECT_EQ(drive->last().axis_rates, Vector3::Zero());  // ramped down at 20 rad/s^2
}

TEST_F(DriveTest, SpeedLimitsScaleTheWholeTwist) {
  placeChassis(0.0);
  drive->mux().setCmdVel(0.0, Vector3(10.0, 0.0, 1.0));  // 100 rad/s wheels: far beyond 30
  const DriveStep d = drive->step(0.0);
  EXPECT_NEAR(d.axis_rates.cwiseAbs().maxCoeff(), p.wheel_speed_max, 1e-9);
  EXPECT_LT(d.speed_scale, 1.0);
  const Vector3 full = axesFromTwist(p, 0.0, Vector3(10.0, 0.0, 1.0));
  EXPECT_LT(test::ratioError(d.axis_rates, full), kRatioTolerance);
}

// At the speed limit the rates sent are within it exactly: scaled by limit / |rate| they came
// out a rounding above it (30.000000000000004 rad/s), which plc_bridge rejects as out of range
// (192 of 4857 commands in a new user's run at full speed). Random headings, commands and
// platform rates; the axis ratios kept.
TEST_F(DriveTest, RatesAtTheSpeedLimitAreNeverAboveIt) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3 limits(p.wheel_speed_max, p.wheel_speed_max, p.platform_speed_max);
  int at_limit = 0;
  for (int i = 0; i < 20000; ++i) {
    SetUp();
    const double theta_c = kPi * u(rng);
    placeChassis(theta_c);
    const Vector3 command(5.0 * u(rng), 5.0 * u(rng), 3.0 * u(rng));  // beyond the limits
    drive->mux().setCmdVel(0.0, command);
    const DriveStep d = drive->step(0.0);
    for (int k = 0; k < 3; ++k) {
      ASSERT_LE(std::abs(d.axis_rates[k]), limits[k])
          << "axis " << k << " at theta_c " << theta_c << ", command " << command.transpose();
    }
    if ((d.axis_rates.cwiseAbs() - limits).maxCoeff() == 0.0) ++at_limit;
    const Vector3 unlimited =
        axesFromTwist(p, theta_c, Vector3(d.comp.v.x(), d.comp.v.y(), d.input.wp));
    EXPECT_LT(test::ratioError(d.axis_rates, unlimited), kRatioTolerance);
  }
  EXPECT_GT(at_limit, 10000);  // one axis exactly at its limit: the case that rounded over
}

// The body's speed limits: forward and backward differ, the lateral and the turn rate have
// their own, all by the one factor with the axes' limits (the most restrictive wins), and the
// step says which acted.
TEST_F(DriveTest, TheBodysSpeedLimitsScaleTheTwistAndSayWhichActed) {
  s.compensation.enabled = false;  // the twist as commanded
  s.body.forward_speed = 0.2;
  s.body.backward_speed = 0.1;
  s.body.lateral_speed = 0.05;
  drive->reconfigure(s);
  placeChassis(0.0);
  drive->mux().setCmdVel(0.0, Vector3(0.4, 0.0, 0.0));
  DriveStep d = drive->step(0.0);
  EXPECT_NEAR(d.twist_out.x(), 0.2, 1e-9);
  EXPECT_EQ(d.acting, Bound::kBodySpeed);
  drive->mux().setCmdVel(0.004, Vector3(-0.4, 0.04, 0.0));
  d = drive->step(0.004);
  EXPECT_NEAR(d.twist_out.x(), -0.1, 1e-9);  // backwards: 0.1
  EXPECT_NEAR(d.twist_out.y(), 0.01, 1e-9);  // the same factor on the whole twist
  drive->mux().setCmdVel(0.008, Vector3(0.01, 0.1, 0.0));
  d = drive->step(0.008);
  EXPECT_NEAR(d.twist_out.y(), 0.05, 1e-9);
  drive->mux().setCmdVel(0.012, Vector3(0.05, 0.0, 0.0));  // within all: none acts
  EXPECT_EQ(drive->step(0.012).acting, Bound::kNone);
  s.body.forward_speed = 100.0;  // the axes' own limit is the tighter one
  drive->reconfigure(s);
  drive->mux().setCmdVel(0.016, Vector3(10.0, 0.0, 0.0));
  EXPECT_EQ(drive->step(0.016).acting, Bound::kAxisSpeed);
  s.body.turn_rate = -1.0;
  EXPECT_THROW(drive->reconfigure(s), config::Error);
}

// A body acceleration limit: the body's linear.x rises at 0.5 m/s^2 however fast the axes may.
TEST_F(DriveTest, TheBodysAccelerationLimitHoldsTheTwist) {
  s.body.accel = 0.5;
  drive->reconfigure(s);
  placeChassis(0.0);
  drive->mux().setCmdVel(0.0, Vector3(0.3, 0.0, 0.0));
  double prev = 0.0, t = 0.0;
  for (int k = 0; k < 200; ++k, t += kPeriod) {
    drive->mux().setCmdVel(t, Vector3(0.3, 0.0, 0.0));
    const DriveStep d = drive->step(t);
    EXPECT_LE(d.twist_out.x() - prev, 0.5 * kPeriod + 1e-12) << k;
    if (k < 100) {
      EXPECT_EQ(d.acting, Bound::kBodyAccel) << k;
    }
    prev = d.twist_out.x();
  }
  EXPECT_NEAR(prev, 0.3, 1e-9);
}

// Open loop (diff_drive's open_loop): the pose follows the commanded axis rates, the encoders
// are ignored for it.
TEST_F(DriveTest, OpenLoopOdometryIntegratesTheCommand) {
  DriveSettings open = s;
  open.odometry.open_loop = true;
  DriveController d(p, open);
  d.setEnabled(true);
  d.mux().setCmdVel(0.0, Vector3(0.5, 0.0, 0.0));
  double t = 0.0;
  for (int k = 0; k <= 250; ++k, t += kPeriod) {
    d.mux().setCmdVel(t, Vector3(0.5, 0.0, 0.0));
    d.step(t);
    d.odometry().update(t, 1, Vector3::Zero(), {});  // encoders that do not move
  }
  EXPECT_NEAR(d.odometry().configuration().q[kX], 0.5 * 250 * kPeriod, 1e-9);
  EXPECT_NEAR(d.odometry().twistBase().x(), 0.5, 1e-9);
}

TEST_F(DriveTest, DisabledSendsZeroWithoutEnableAndResetGoesOutOnce) {
  placeChassis(0.0);
  drive->setEnabled(false);
  drive->mux().setCmdVel(0.0, Vector3(0.3, 0.0, 0.0));
  DriveStep d = drive->step(0.0);
  EXPECT_FALSE(d.enable);
  EXPECT_EQ(d.axis_rates, Vector3::Zero());
  drive->requestReset();
  EXPECT_TRUE(drive->step(0.004).reset);
  EXPECT_FALSE(drive->step(0.008).reset);
}

// Off, the step's demand is reported; on, a start far beyond the motors is held to their bound,
// along the command's direction, and the robot still reaches the commanded speed.
TEST_F(DriveTest, TheDynamicLimiterHoldsAStartWithinTheTorqueBound) {
  placeChassis(0.0);
  drive->mux().setCmdVel(0.0, Vector3(0.5, 0.0, 0.2));
  const DriveStep off = drive->step(0.0);  // 0 to 5 rad/s in one period: 1250 rad/s^2
  EXPECT_GT(off.dynamics.demand.torque.head<2>().cwiseAbs().maxCoeff(), p.wheel_torque_max);
  EXPECT_FALSE(off.dynamics.limited);

  s.dynamics.enabled = true;
  auto on = std::make_unique<DriveController>(p, s);
  on->setEnabled(true);
  on->odometry().update(0.0, 1, Vector3::Zero(), {});
  on->mux().setCmdVel(0.0, Vector3(0.5, 0.0, 0.2));
  const DriveStep d = on->step(0.0);
  EXPECT_TRUE(d.dynamics.limited);
  EXPECT_TRUE(d.acting == Bound::kTorque || d.acting == Bound::kTraction) << toString(d.acting);
  EXPECT_LE(d.dynamics.demand.torque.head<2>().cwiseAbs().maxCoeff(),
            s.dynamics.torque_fraction * p.wheel_torque_max * (1 + 1e-9));
  EXPECT_LE(d.dynamics.demand.traction_use_max, s.dynamics.traction_use + 1e-9);
  EXPECT_LT(test::ratioError(d.axis_rates, off.axis_rates), kRatioTolerance);
  double t = 0.0;
  for (; t < 2.0; t += kPeriod) {
    on->mux().setCmdVel(t, Vector3(0.5, 0.0, 0.2));
    on->step(t);  // no feedback: the configuration estimate stays at the start
  }
  EXPECT_LT((on->last().axis_rates - off.axis_rates).norm(), 1e-6) << "the speed is reached";
  EXPECT_FALSE(on->last().dynamics.limited);
}

TEST_F(DriveTest, APayloadAtRunTimeIsCheckedAndTheDemandFollowsIt) {
  placeChassis(0.0);
  EXPECT_THROW(drive->setPayload(-1.0, 0.0, 0.0, 0.4), config::Error);
  EXPECT_EQ(drive->params().payload_mass, p.payload_mass);  // unchanged
  try {  // 300 kg a metre out to the side: the robot would tip where it stands
    drive->setPayload(300.0, 0.0, 1.0, 0.4);
    ADD_FAILURE() << "a tipping payload accepted";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("tips the robot"), std::string::npos) << e.what();
  }
  EXPECT_EQ(drive->params().payload_mass, p.payload_mass);
  drive->setPayload(80.0, 0.15, 0.0, 0.6);
  EXPECT_EQ(drive->params().payload_mass, 80.0);
  const DriveStep d = drive->step(0.0);
  EXPECT_NEAR(d.dynamics.demand.margin,
              tipoverMargin(drive->params(), drive->odometry().configuration()), 1e-9);
  EXPECT_LT(d.dynamics.demand.margin, tipoverMargin(p, drive->odometry().configuration()));
}

TEST_F(DriveTest, BadSettingsAreRefusedNamingTheField) {
  DriveSettings bad = s;
  bad.wheel_speed_max = p.wheel_speed_max + 1.0;
  try {
    drive->reconfigure(bad);
    FAIL();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("wheel_speed_max"), std::string::npos);
  }
  EXPECT_EQ(drive->settings().wheel_speed_max, p.wheel_speed_max);  // unchanged
  for (const double lookahead : {-1e-3, 1.0 + 1e-3}) {
    DriveSettings far = s;
    far.lookahead = lookahead;
    try {
      drive->reconfigure(far);
      FAIL() << lookahead;
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find("dynamic_lookahead"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace odd::drive
