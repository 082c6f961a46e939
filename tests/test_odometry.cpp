// drive_node's odometry (src/drive/odometry.cpp) against closed forms: straight, arc, strafe,
// platform spin, the caster's swing estimated from its constraint; its twist's window against a
// quantised clock, its calibration, reset and set without a jump, spike and NaN rejection, and a
// new PLC session's rebaseline.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include "offset_diff_drive/drive/odometry.h"
#include "test_fixtures.h"

namespace odd::drive {
namespace {

using test::kAngleTolerance;
using test::kPositionTolerance;
constexpr double kPeriod = 0.004;          // [s]
constexpr double kCasterTolerance = 1e-6;  // [rad] RK4 against the closed form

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
  void SetUp() override {
    ASSERT_EQ(odom.update(0.0, 1, Vector3::Zero(), {}), SampleResult::kBaseline);
  }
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
    const double stamp = k * kPeriod + jitter(gen);          // when the frame arrived
    const double sampled = std::floor(stamp * 1000) / 1000;  // the encoders' last 1 ms cycle
    const Vector3 axes = Vector3(w, w, 0.0) * sampled;
    ASSERT_NE(odom.update(stamp, 1, axes, {}), SampleResult::kSpike);
    single.update(stamp, 1, axes, {});
    if (k > 20) {
      worst_window = std::max(worst_window, std::abs(odom.twistBase().x() - p.R * w));
      worst_single = std::max(worst_single, std::abs(single.twistBase().x() - p.R * w));
    }
  }
  std::printf(
      "twist error with a 1 ms encoder grid: one interval %.3f m/s, window of 10 %.3f m/s\n",
      worst_single, worst_window);
  EXPECT_GT(worst_single, 0.2);                 // the spikes of the issue
  EXPECT_LT(worst_window, 0.2 * worst_single);  // a tenth of them, about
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
  EXPECT_THROW(Odometry(p, bad), config::Error);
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
  enc.run(Vector3(5.0, 5.0, 0.0), kPeriod);                   // one period straight on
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
  EXPECT_EQ(odom.update(enc.t + kPeriod, 1, enc.axes + Vector3(100.0, 0, 0), {}),
            SampleResult::kSpike);
  EXPECT_EQ(odom.update(enc.t + kPeriod, 1, Vector3(std::nan(""), 0, 0), {}),
            SampleResult::kNonFinite);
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

}  // namespace
}  // namespace odd::drive
