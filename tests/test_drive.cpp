// drive_node's ROS-free logic: the command mux and its timeouts, the cmd_vel turn-rate
// estimate, the direction-keeping limits of acceleration and jerk, of the axes and of the body
// twist (a property test over random commands), the odometry against closed forms (straight,
// arc, strafe, platform spin, the caster's swing), its twist's window against a quantised
// clock, its calibration and open loop, reset and set without a jump, spike and NaN rejection,
// and one period of the drive: eq. 25 on the measured heading, the body's speed limits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "offset_diff_drive/drive/drive_core.h"
#include "test_fixtures.h"

namespace odd::drive {
namespace {

using test::kAngleTolerance;
using test::kPositionTolerance;
constexpr double kPeriod = 0.004;           // [s]
constexpr double kRateTolerance = 1e-9;     // [rad/s]
constexpr double kRatioTolerance = 1e-9;    // [-]
constexpr double kCasterTolerance = 1e-6;   // [rad] RK4 against the closed form

// ------------------------------------------------------------------------------------------
// Command mux

TEST(CommandMux, CmdVelWinsWhileFreshThenTheSetpointThenNothing) {
  MuxSettings s;
  s.cmd_vel_timeout = 0.5;
  s.setpoint_timeout = 0.1;
  CommandMux mux(s);
  EXPECT_EQ(mux.select(0.0, 0.0).source, Source::kNone);
  TaskCommand sp;
  sp.v = Vec2(0.3, 0.0);
  sp.omega = 0.1;
  mux.setSetpoint(0.0, sp, /*in_odom=*/true);
  EXPECT_EQ(mux.select(0.05, 0.0).source, Source::kSetpoint);
  mux.setCmdVel(0.05, Vector3(0.0, 0.2, 0.0));  // an operator takes over
  mux.setSetpoint(0.06, sp, true);
  const CommandMux::Selected both = mux.select(0.07, kPi / 2);
  EXPECT_EQ(both.source, Source::kCmdVel);
  // cmd_vel is in base_link: +y of a platform facing +y is -x in odom.
  EXPECT_NEAR(both.command.v.x(), -0.2, 1e-12);
  EXPECT_NEAR(both.command.v.y(), 0.0, 1e-12);
  mux.setSetpoint(0.5, sp, true);
  EXPECT_EQ(mux.select(0.55, 0.0).source, Source::kCmdVel);  // 0.5 s old: still fresh
  const CommandMux::Selected later = mux.select(0.56, 0.0);
  EXPECT_EQ(later.source, Source::kSetpoint);
  EXPECT_TRUE(later.cmd_vel_timed_out);
  const CommandMux::Selected none = mux.select(0.7, 0.0);
  EXPECT_EQ(none.source, Source::kNone);
  EXPECT_TRUE(none.setpoint_timed_out);
  EXPECT_EQ(none.command.v, Vec2::Zero());
}

TEST(CommandMux, ATimeoutOfZeroNeverExpires) {
  MuxSettings s;
  s.cmd_vel_timeout = 0.0;
  CommandMux mux(s);
  mux.setCmdVel(0.0, Vector3(0.1, 0.0, 0.0));
  EXPECT_EQ(mux.select(3600.0, 0.0).source, Source::kCmdVel);
  EXPECT_FALSE(mux.select(3600.0, 0.0).cmd_vel_timed_out);
}

TEST(CommandMux, ASetpointInBaseLinkIsTurnedByThePlatformHeading) {
  CommandMux mux(MuxSettings{});
  TaskCommand sp;
  sp.v = Vec2(1.0, 0.0);
  mux.setSetpoint(0.0, sp, /*in_odom=*/false);
  const Vec2 v = mux.select(0.0, 0.3).command.v;
  EXPECT_NEAR(v.x(), std::cos(0.3), 1e-12);
  EXPECT_NEAR(v.y(), std::sin(0.3), 1e-12);
}

// The omega of a cmd_vel is angular.z plus the rate of its direction in base_link.
TEST(CommandMux, TheCmdVelTurnRateIsAngularZPlusTheDirectionsRate) {
  MuxSettings s;
  s.omega_filter = 0.1;
  CommandMux mux(s);
  const double direction_rate = 0.5, wz = 0.2;  // [rad/s]
  for (int i = 0; i <= 100; ++i) {              // 2 s at 50 Hz
    const double t = 0.02 * i;
    mux.setCmdVel(t, Vector3(0.4 * std::cos(direction_rate * t), 0.4 * std::sin(direction_rate * t), wz));
  }
  EXPECT_NEAR(mux.select(2.0, 0.0).command.omega, wz + direction_rate, 1e-6);
  // Stopped: no direction, no rate.
  mux.setCmdVel(2.02, Vector3(0.0, 0.0, wz));
  EXPECT_NEAR(mux.select(2.02, 0.0).command.omega, wz, 1e-12);
  EXPECT_THROW(mux.setCmdVel(2.04, Vector3(std::nan(""), 0.0, 0.0)), std::invalid_argument);
}

// A step in the commanded direction (the experiments' hits: 84 deg at once) is not a turn; a
// change just under omega_step still is.
TEST(CommandMux, AStepInTheDirectionIsNotATurn) {
  MuxSettings s;
  s.omega_filter = 0.1;
  s.omega_step = 0.5;
  const double wz = 0.2;
  CommandMux mux(s);
  mux.setCmdVel(0.0, Vector3(-0.05, 0.0, wz));
  mux.setCmdVel(0.004, Vector3(-0.05, 0.5, wz));  // the hit: direction 180 -> 95.7 deg
  EXPECT_NEAR(mux.select(0.004, 0.0).command.omega, wz, 1e-12);
  mux.setCmdVel(0.008, Vector3(-0.05, 0.5, wz));
  EXPECT_NEAR(mux.select(0.008, 0.0).command.omega, wz, 1e-12);
  mux.setCmdVel(0.012, Vector3(-0.05, 0.0, wz));  // and back
  EXPECT_NEAR(mux.select(0.012, 0.0).command.omega, wz, 1e-12);
  // 0.49 rad in one 4 ms period is taken as a turn (the filter's first step of 122.5 rad/s).
  CommandMux turn(s);
  turn.setCmdVel(0.0, Vector3(1.0, 0.0, 0.0));
  turn.setCmdVel(0.004, Vector3(std::cos(0.49), std::sin(0.49), 0.0));
  const double a = 1.0 - std::exp(-0.004 / 0.1);
  EXPECT_NEAR(turn.select(0.004, 0.0).command.omega, a * 0.49 / 0.004, 1e-9);
}

TEST(CommandMux, BadSettingsAreRefusedByName) {
  MuxSettings s;
  s.cmd_vel_timeout = -1.0;
  try {
    CommandMux mux(s);
    FAIL() << "accepted a negative timeout";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cmd_vel_timeout"), std::string::npos) << e.what();
  }
  s = MuxSettings{};
  s.omega_filter = std::nan("");
  EXPECT_THROW(CommandMux{s}, ConfigError);
  s = MuxSettings{};
  s.omega_step = 0.0;
  EXPECT_THROW(CommandMux{s}, ConfigError);
}

// ------------------------------------------------------------------------------------------
// Acceleration limit

double ratioError(const Vector3& a, const Vector3& b) {
  return (a.normalized() - b.normalized()).cwiseAbs().maxCoeff();
}

TEST(AxisLimiter, WithinTheLimitsTheCommandPassesUnchanged) {
  const Vector3 accel(20, 20, 10);
  const AccelLimited r = limitAxisAcceleration(Vector3(1.0, 1.05, 0.5), Vector3(0.95, 1.0, 0.48),
                                               accel, kPeriod);
  EXPECT_FALSE(r.limited);
  EXPECT_EQ(r.rates, Vector3(1.0, 1.05, 0.5));
}

TEST(AxisLimiter, ALargeStepIsScaledKeepingTheDirection) {
  const Vector3 accel(20, 20, 10), desired(10.0, -8.0, 2.0);
  Vector3 prev = Vector3::Zero();
  int steps = 0;
  while (prev != desired) {
    const AccelLimited r = limitAxisAcceleration(desired, prev, accel, kPeriod);
    ASSERT_TRUE(r.direction_kept);
    if (r.rates.norm() > 0) {
      ASSERT_LT(ratioError(r.rates, desired), kRatioTolerance) << steps;
    }
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all());
    prev = r.rates;
    ASSERT_LT(++steps, 1000);
  }
  EXPECT_EQ(steps, 125);  // the fastest axis, 10 rad/s at 20 rad/s^2
}

TEST(AxisLimiter, AZeroCommandIsTheRampThatKeepsTheDirection) {
  const Vector3 accel(20, 20, 10), start(6.0, 4.0, -1.5);
  Vector3 prev = start;
  int steps = 0;
  while (prev.norm() > 0.0) {
    const AccelLimited r = limitAxisAcceleration(Vector3::Zero(), prev, accel, kPeriod);
    ASSERT_TRUE(r.direction_kept);
    if (r.rates.norm() > 0) {
      ASSERT_LT(ratioError(r.rates, start), kRatioTolerance) << steps;
    }
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all());
    prev = r.rates;
    ASSERT_LT(++steps, 1000);
  }
  // The platform's 1.5 rad/s at 10 rad/s^2 would take 0.15 s; the wheels' 6 at 20 take 0.3 s:
  // the slowest to stop sets the common pace.
  EXPECT_EQ(steps, 75);
}

TEST(AxisLimiter, BrakingToASlowerCommandKeepsTheDirection) {
  const Vector3 accel(20, 20, 10), desired(1.0, 0.8, 0.1);
  Vector3 prev = 10.0 * desired;
  int steps = 0;
  while (prev != desired) {
    const AccelLimited r = limitAxisAcceleration(desired, prev, accel, kPeriod);
    ASSERT_TRUE(r.direction_kept) << steps;
    ASSERT_GE(r.scale, 1.0);  // still above the command while braking to it
    ASSERT_LT(ratioError(r.rates, desired), kRatioTolerance);
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all());
    prev = r.rates;
    ASSERT_LT(++steps, 1000);
  }
  EXPECT_EQ(steps, 113);  // from 10 to 1 rad/s at 20 rad/s^2
}

TEST(AxisLimiter, ATurnFasterThanTheAxesConvergesWithinTheLimits) {
  const Vector3 accel(20, 20, 10), desired(-3.0, 3.0, 1.0);
  Vector3 prev(3.0, 3.0, 0.0);
  bool turned = false;
  for (int k = 0; k < 500; ++k) {
    const AccelLimited r = limitAxisAcceleration(desired, prev, accel, kPeriod);
    turned = turned || !r.direction_kept;
    ASSERT_TRUE(((r.rates - prev).array().abs() <= accel.array() * kPeriod + 1e-12).all()) << k;
    prev = r.rates;
  }
  EXPECT_TRUE(turned);
  EXPECT_LT((prev - desired).norm(), 1e-9);
  EXPECT_THROW(limitAxisAcceleration(desired, prev, Vector3(0, 1, 1), kPeriod),
               std::invalid_argument);
}

// ------------------------------------------------------------------------------------------
// Odometry

// Feeds constant axis rates at 250 Hz for `seconds` from the current readings.
struct Encoders {
  Odometry& odom;
  double t = 0.0;
  Vector3 axes = Vector3::Zero();
  void run(const Vector3& rates, double seconds, std::optional<double> caster = {}) {
    const int n = static_cast<int>(std::lround(seconds / kPeriod));
    for (int i = 0; i < n; ++i) {
      t += kPeriod;
      axes += rates * kPeriod;
      ASSERT_EQ(odom.update(t, 1, axes, caster), SampleResult::kAccepted);
    }
  }
};

struct OdometryTest : ::testing::Test {
  RobotParams p = test::otbot1();
  OdometrySettings settings;
  Odometry odom{p, settings};
  Encoders enc{odom};
  void SetUp() override { ASSERT_EQ(odom.update(0.0, 1, Vector3::Zero(), {}), SampleResult::kBaseline); }
};

TEST_F(OdometryTest, StraightAlongTheChassisAxis) {
  const double w = 5.0;  // [rad/s] both wheels
  enc.run(Vector3(w, w, 0.0), 2.0);
  EXPECT_NEAR(odom.configuration().q[kX], p.R * w * 2.0, kPositionTolerance);
  EXPECT_NEAR(odom.configuration().q[kY], 0.0, kPositionTolerance);
  EXPECT_NEAR(odom.thetaP(), 0.0, kAngleTolerance);
  const Vector3 tw = odom.twistBase();
  EXPECT_NEAR(tw.x(), p.R * w, 1e-12);
  EXPECT_NEAR(tw.y(), 0.0, 1e-12);
}

TEST_F(OdometryTest, AnArcMatchesTheClosedForm) {
  const double wl = 2.0, wr = 6.0, T = 3.0;
  enc.run(Vector3(wl, wr, 0.0), T);
  const double v = p.R * (wl + wr) / 2, w = p.R * (wr - wl) / p.d2;  // eq. 10
  const double tc = w * T;
  // W starts at -d1 e1 and moves on a circle of radius v / w; p = W + d1 e1.
  const Vec2 W = Vec2(-p.d1, 0.0) + (v / w) * Vec2(std::sin(tc), 1.0 - std::cos(tc));
  const Vec2 pe = W + p.d1 * unit(tc);
  EXPECT_NEAR(odom.configuration().q[kX], pe.x(), kPositionTolerance);
  EXPECT_NEAR(odom.configuration().q[kY], pe.y(), kPositionTolerance);
  EXPECT_NEAR(odom.thetaC(), tc, kAngleTolerance);
  EXPECT_NEAR(odom.thetaP(), tc, kAngleTolerance);  // phi = 0
}

// A strafe of the platform: the wheels turn the chassis about W, the platform joint holds
// theta_p; p moves on the circle of radius d1 around W with the platform's heading fixed.
TEST_F(OdometryTest, AStrafeIsACircleAboutTheAxleWithTheHeadingHeld) {
  const double wc = 0.5;  // chassis turn rate [rad/s]
  const double ww = wc * p.d2 / (2 * p.R);
  enc.run(Vector3(-ww, ww, -wc), 2.0);
  const double tc = wc * 2.0;
  const Vec2 pe = Vec2(-p.d1, 0.0) + p.d1 * unit(tc);
  EXPECT_NEAR(odom.configuration().q[kX], pe.x(), kPositionTolerance);
  EXPECT_NEAR(odom.configuration().q[kY], pe.y(), kPositionTolerance);
  EXPECT_NEAR(odom.thetaP(), 0.0, kAngleTolerance);
  EXPECT_NEAR(odom.thetaC(), tc, kAngleTolerance);
  // Its velocity is along e2 throughout: the twist, the mean over the window (10 periods),
  // points along e2 of the window's middle, at the speed of the chord.
  const Vector3 tw = odom.twistBase();
  const double window = settings.velocity_window * kPeriod;
  const Vec2 e2 = unit(tc - 0.5 * wc * window + kPi / 2);
  const double chord = p.d1 * wc * std::sin(0.5 * wc * window) / (0.5 * wc * window);
  EXPECT_NEAR(tw.x(), chord * e2.x(), 1e-6);
  EXPECT_NEAR(tw.y(), chord * e2.y(), 1e-6);
}

// Issue 16: the twist was one interval's position difference and spiked (0.52 to 1.32 m/s at a
// steady 1 m/s) whenever the encoders and the PLC clock disagreed by a quantum: a PLC that
// samples its encoders on a 1 ms grid but stamps the frame with its arrival. The mean over the
// window divides that quantum by the window's length; the pose stays the exact arc.
TEST_F(OdometryTest, TheWindowAveragesAQuantisedClockAndDelaysByHalfIt) {
  const double w = 10.0;  // [rad/s] both wheels: R w = 1 m/s
  OdometrySettings one = settings;
  one.velocity_window = 1;
  Odometry single(p, one);
  single.update(0.0, 1, Vector3::Zero(), {});
  std::mt19937 gen(4);
  std::uniform_real_distribution<double> jitter(0.0, 0.001);
  double worst_window = 0, worst_single = 0;
  for (int k = 1; k <= 500; ++k) {
    const double stamp = k * kPeriod + jitter(gen);         // when the frame arrived
    const double sampled = std::floor(stamp * 1000) / 1000;  // the encoders' last 1 ms cycle
    const Vector3 axes = Vector3(w, w, 0.0) * sampled;
    ASSERT_NE(odom.update(stamp, 1, axes, {}), SampleResult::kSpike);
    single.update(stamp, 1, axes, {});
    if (k > 20) {
      worst_window = std::max(worst_window, std::abs(odom.twistBase().x() - p.R * w));
      worst_single = std::max(worst_single, std::abs(single.twistBase().x() - p.R * w));
    }
  }
  std::printf("twist error with a 1 ms encoder grid: one interval %.3f m/s, window of 10 %.3f m/s\n",
              worst_single, worst_window);
  EXPECT_GT(worst_single, 0.2);                  // the spikes of the issue
  EXPECT_LT(worst_window, 0.2 * worst_single);   // a tenth of them, about
  // The pose is the encoders' exact arc whatever the window.
  EXPECT_NEAR(odom.configuration().q[kX], single.configuration().q[kX], 1e-12);
  // A step in speed reaches the twist over the window: half of it after half the window.
  Odometry step(p, settings);
  Encoders e{step};
  step.update(0.0, 1, Vector3::Zero(), {});
  e.run(Vector3(w, w, 0.0), 0.2);
  e.run(Vector3(2 * w, 2 * w, 0.0), 0.5 * settings.velocity_window * kPeriod);
  EXPECT_NEAR(step.twistBase().x(), 1.5 * p.R * w, 1e-9);
  e.run(Vector3(2 * w, 2 * w, 0.0), 0.5 * settings.velocity_window * kPeriod);
  EXPECT_NEAR(step.twistBase().x(), 2.0 * p.R * w, 1e-9);
}

// diff_drive's calibration: the odometry's wheel radius and separation are the set's times the
// multipliers; nothing else uses them.
TEST_F(OdometryTest, TheMultipliersCalibrateTheOdometryAlone) {
  OdometrySettings cal = settings;
  cal.wheel_radius_multiplier = 1.1;
  cal.wheel_separation_multiplier = 1.25;
  Odometry calibrated(p, cal);
  Encoders c{calibrated};
  calibrated.update(0.0, 1, Vector3::Zero(), {});
  enc.run(Vector3(2.0, 4.0, 0.0), 1.0);
  c.run(Vector3(2.0, 4.0, 0.0), 1.0);
  // theta_c = R (alpha_R - alpha_L) / d2 (eq. 10): 1.1 / 1.25 of the uncalibrated one.
  EXPECT_NEAR(calibrated.thetaC(), odom.thetaC() * 1.1 / 1.25, 1e-12);
  EXPECT_NEAR(calibrated.twistBase().x() / odom.twistBase().x(), 1.1, 0.02);
  OdometrySettings bad = settings;
  bad.wheel_radius_multiplier = 0.0;
  EXPECT_THROW(Odometry(p, bad), ConfigError);
}

TEST_F(OdometryTest, APurePlatformSpinTurnsInPlace) {
  enc.run(Vector3(0.0, 0.0, 1.2), 1.5);
  EXPECT_NEAR(odom.configuration().q[kX], 0.0, kPositionTolerance);
  EXPECT_NEAR(odom.configuration().q[kY], 0.0, kPositionTolerance);
  EXPECT_NEAR(odom.thetaP(), 1.8, kAngleTolerance);
  EXPECT_NEAR(odom.thetaC(), 0.0, kAngleTolerance);
  EXPECT_NEAR(odom.twistBase().z(), 1.2, 1e-12);
}

// Without a caster encoder the angle follows the caster's constraint: pulling straight,
// beta' = v cos(beta) / d3, so beta(t) = asin(tanh(atanh(sin beta0) + v t / d3)).
TEST_F(OdometryTest, TheCasterIsEstimatedFromItsConstraintWithoutAnEncoder) {
  const double w = -3.0, T = 1.0;  // pulling: p moves along -e1
  const double beta0 = odom.configuration().beta();
  enc.run(Vector3(w, w, 0.0), T);
  const double v = -p.R * w;  // speed [m/s]
  const double expected = std::asin(std::tanh(std::atanh(std::sin(beta0)) + v * T / p.d3));
  EXPECT_NEAR(odom.configuration().beta(), expected, kCasterTolerance);
  EXPECT_FALSE(odom.casterMeasured());
  enc.run(Vector3(w, w, 0.0), 0.1, 0.25);  // measured: taken as it is
  EXPECT_TRUE(odom.casterMeasured());
  EXPECT_EQ(odom.configuration().beta(), 0.25);
}

TEST_F(OdometryTest, ResetAndSetMoveThePoseWithoutAJumpInWhatFollows) {
  enc.run(Vector3(4.0, 5.0, 0.3), 1.0);
  odom.reset();
  EXPECT_EQ(odom.configuration().p(), Vec2::Zero());
  EXPECT_EQ(odom.thetaP(), 0.0);
  EXPECT_NEAR(odom.thetaC(), -enc.axes[2], kAngleTolerance);  // theta_c = theta_p - phi
  enc.run(Vector3(5.0, 5.0, 0.0), kPeriod);  // one period straight on
  const double step = p.R * 5.0 * kPeriod;
  EXPECT_NEAR(odom.configuration().p().norm(), step, 1e-12);  // one period's motion, no more
  odom.set(2.0, -1.0, 0.5);
  enc.run(Vector3(5.0, 5.0, 0.0), kPeriod);
  const Vec2 moved = odom.configuration().p() - Vec2(2.0, -1.0);
  EXPECT_NEAR(moved.norm(), step, 1e-12);
  EXPECT_NEAR(std::atan2(moved.y(), moved.x()), odom.thetaC(), 1e-9);  // along e1
}

TEST_F(OdometryTest, SpikesAndNonFiniteSamplesAreRejectedAndCounted) {
  Odometry clean(p, settings);
  Encoders ref{clean};
  clean.update(0.0, 1, Vector3::Zero(), {});
  ref.run(Vector3(3.0, 4.0, 0.0), 0.48);
  enc.run(Vector3(3.0, 4.0, 0.0), 0.24);
  // One reading 100 rad off (an encoder glitch), then one NaN.
  EXPECT_EQ(odom.update(enc.t + kPeriod, 1, enc.axes + Vector3(100.0, 0, 0), {}), SampleResult::kSpike);
  EXPECT_EQ(odom.update(enc.t + kPeriod, 1, Vector3(std::nan(""), 0, 0), {}), SampleResult::kNonFinite);
  EXPECT_EQ(odom.update(enc.t, 1, enc.axes, {}), SampleResult::kNotNewer);
  enc.run(Vector3(3.0, 4.0, 0.0), 0.24);
  EXPECT_NEAR((odom.configuration().p() - clean.configuration().p()).norm(), 0.0, 1e-9);
  EXPECT_EQ(odom.counters().spikes, 1);
  EXPECT_EQ(odom.counters().non_finite, 1);
  EXPECT_EQ(odom.counters().not_newer, 1);
  // A real jump (the encoders were re-zeroed): after rebaseline_after spikes it is taken as
  // the new reference, and the pose does not jump.
  const Vec2 before = odom.configuration().p();
  const Vector3 jumped = enc.axes + Vector3(500.0, 500.0, 0.0);
  SampleResult r = SampleResult::kSpike;
  for (int i = 0; i < settings.rebaseline_after; ++i) {
    enc.t += kPeriod;
    r = odom.update(enc.t, 1, jumped, {});
  }
  EXPECT_EQ(r, SampleResult::kRebaselined);
  EXPECT_EQ(odom.configuration().p(), before);
  enc.axes = jumped;
  enc.run(Vector3(3.0, 3.0, 0.0), 0.1);
  EXPECT_NEAR((odom.configuration().p() - before).norm(), p.R * 3.0 * 0.1, 1e-6);
}

TEST_F(OdometryTest, ANewPlcSessionRebaselines) {
  enc.run(Vector3(3.0, 3.0, 0.0), 0.2);
  const Vec2 before = odom.configuration().p();
  EXPECT_EQ(odom.update(enc.t + kPeriod, 2, Vector3::Zero(), {}), SampleResult::kBaseline);
  EXPECT_EQ(odom.configuration().p(), before);  // encoders restarted at 0: no jump
}

// ------------------------------------------------------------------------------------------
// One period of the drive

// The limits of acceleration and jerk, of the axes and of the body twist, over random commands
// and states: never exceeded (the jerk only where jerk_relaxed does not say so), and the axis
// ratios of the command kept to 1e-9 whenever the factor could be used.
TEST(RateLimiter, NoLimitIsEverExceededAndTheDirectionIsKept) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-20.0, 20.0), pick(0.0, 1.0);
  const RobotParams p = test::otbot1();
  int kept = 0, relaxed = 0, fallbacks = 0;
  for (int run = 0; run < 300; ++run) {
    RateLimits l = axisLimits(Vector3(20, 20, 10), Vector3(400, 400, 200));
    const Matrix3 J = jacobian(p, u(gen));
    for (int i = 0; i < 3; ++i) {
      RateRow r;
      r.c = J.row(i).transpose();
      r.accel = i < 2 ? 1.0 : 2.0;
      r.jerk = i < 2 ? 20.0 : 40.0;
      r.accel_bound = Bound::kBodyAccel;
      r.jerk_bound = Bound::kBodyJerk;
      l.add(r);
    }
    Vector3 accel = Vector3::Zero(), prev = Vector3::Zero();
    Vector3 desired(u(gen), u(gen), 0.3 * u(gen));
    for (int k = 0; k < 400; ++k) {
      if (pick(gen) < 0.02) desired = Vector3(u(gen), u(gen), 0.3 * u(gen));
      if (pick(gen) < 0.01) desired = Vector3::Zero();
      // Periods of different lengths, as drive_node steps on feedback and on each cmd_vel.
      const double dt = pick(gen) < 0.3 ? 0.1 * kPeriod : kPeriod;
      const AccelLimited r = limitRates(desired, prev, accel, l, dt);
      for (int i = 0; i < l.count; ++i) {
        const RateRow& row = l.rows[static_cast<std::size_t>(i)];
        const double change = row.c.dot(r.rates - prev);
        ASSERT_LE(std::abs(change), row.accel * dt * (1 + 1e-9) + 1e-12) << run << " " << k;
        if (!r.jerk_relaxed) {
          ASSERT_LE(std::abs(change - row.c.dot(accel) * dt), row.jerk * dt * dt * (1 + 1e-9) + 1e-12)
              << run << " " << k;
        }
      }
      if (r.limited && r.direction_kept && desired.norm() > 0 && r.rates.norm() > 0) {
        ASSERT_LT(ratioError(r.rates, desired), kRatioTolerance) << run << " " << k;
        ++kept;
      }
      relaxed += r.jerk_relaxed;
      fallbacks += !r.direction_kept;
      accel = (r.rates - prev) / dt;
      prev = r.rates;
    }
  }
  std::printf("rate limiter: %d limited periods with the direction kept, %d with the jerk "
              "relaxed, %d turning\n", kept, relaxed, fallbacks);
  EXPECT_GT(kept, 10000);
}

// diff_drive_controller's jerk test, on the axes: from rest towards a step the acceleration
// rises at the jerk limit, the speed as J t^2 / 2, until the acceleration limit.
TEST(RateLimiter, AJerkLimitRampsTheAccelerationUp) {
  const RateLimits l = axisLimits(Vector3(20, 20, 10), Vector3(100, 100, 100));
  Vector3 accel = Vector3::Zero(), prev = Vector3::Zero();
  const Vector3 desired(10.0, 10.0, 0.0);
  for (int k = 1; k <= 50; ++k) {
    const AccelLimited r = limitRates(desired, prev, accel, l, kPeriod);
    const double t = k * kPeriod;
    if (t < 0.19) {  // 100 rad/s^3 reaches 20 rad/s^2 at 0.2 s
      EXPECT_NEAR(r.rates[0], 100.0 * t * (t + kPeriod) / 2.0, 1e-9) << k;  // the discrete J t^2/2
      EXPECT_EQ(r.acting, Bound::kAxisJerk) << k;
    }
    accel = (r.rates - prev) / kPeriod;
    prev = r.rates;
  }
}

struct DriveTest : ::testing::Test {
  RobotParams p = test::otbot1();
  DriveSettings s = DriveSettings::defaults(p);
  std::unique_ptr<DriveCore> drive;
  void SetUp() override {
    s.accel_max = Vector3(1e6, 1e6, 1e6);  // no acceleration limit unless a test sets one
    drive = std::make_unique<DriveCore>(p, s);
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
  EXPECT_NEAR(d.comp.gamma_err, err, 1e-12);  // straight: gamma_goal = pi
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
  EXPECT_LT(ratioError(d.axis_rates, full), kRatioTolerance);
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
  EXPECT_THROW(drive->reconfigure(s), ConfigError);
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
  DriveCore d(p, open);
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
  auto on = std::make_unique<DriveCore>(p, s);
  on->setEnabled(true);
  on->odometry().update(0.0, 1, Vector3::Zero(), {});
  on->mux().setCmdVel(0.0, Vector3(0.5, 0.0, 0.2));
  const DriveStep d = on->step(0.0);
  EXPECT_TRUE(d.dynamics.limited);
  EXPECT_TRUE(d.acting == Bound::kTorque || d.acting == Bound::kTraction) << toString(d.acting);
  EXPECT_LE(d.dynamics.demand.torque.head<2>().cwiseAbs().maxCoeff(),
            s.dynamics.torque_fraction * p.wheel_torque_max * (1 + 1e-9));
  EXPECT_LE(d.dynamics.demand.traction_use_max, s.dynamics.traction_use + 1e-9);
  EXPECT_LT(ratioError(d.axis_rates, off.axis_rates), kRatioTolerance);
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
  EXPECT_THROW(drive->setPayload(-1.0, 0.0, 0.0, 0.4), ConfigError);
  EXPECT_EQ(drive->params().payload_mass, p.payload_mass);  // unchanged
  try {  // 300 kg a metre out to the side: the robot would tip where it stands
    drive->setPayload(300.0, 0.0, 1.0, 0.4);
    ADD_FAILURE() << "a tipping payload accepted";
  } catch (const ConfigError& e) {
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
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("wheel_speed_max"), std::string::npos);
  }
  EXPECT_EQ(drive->settings().wheel_speed_max, p.wheel_speed_max);  // unchanged
}

}  // namespace
}  // namespace odd::drive
