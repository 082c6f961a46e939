// physics_node's logic without sockets or ROS (odd::physics::PlcStandin, StepPacer): the PLC's
// rules in front of the ODE robot: commands answered from the simulated encoders, the axes
// following the commanded rates, rejections unanswered, the PLC's own stop on TIMEOUT, drives
// off when disabled, a model fault as the PLC's FAULT, pause, forces, a reset that keeps the
// encoders, the fault injection's fractions, and absolute deadlines that skip rather than race.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "offset_diff_drive/physics/plc_standin.h"
#include "test_fixtures.h"

namespace odd::physics {
namespace {

constexpr std::int64_t kMs = 1'000'000;      // [ns]
constexpr double kRateTolerance = 0.02;      // [rad/s] of a PI loop in steady state
constexpr double kEncoderTolerance = 1e-9;   // [rad]

Configuration rest() {
  return Configuration::fromPose(0, 0, 0, 0, -kPi / 2);
}

constexpr std::uint32_t kPlcSession = 0x0C1;

struct Bridge {
  std::uint32_t session = 0xB1, sequence = 0;
  std::vector<std::uint8_t> frame(std::uint32_t flags, std::array<double, 3> v = {}) {
    link::CommandFrame f;
    f.session = session;
    f.sequence = ++sequence;
    f.flags = flags;
    f.timeout_us = 20000;
    f.echo_session = kPlcSession;  // the PLC's own: ENABLE is followed (the power-up rule)
    f.velocity = v;
    std::vector<std::uint8_t> b(link::kCommandSize);
    link::encode(f, b.data());
    return b;
  }
};

// The PLC stand-in as physics_node runs it: a command every 4 ms, a step every 1 ms.
struct Fixture {
  explicit Fixture(StandinSettings st = {}, PhysicsSettings ph = {})
      : robot(test::moby()), standin(robot, ph, st, rest(), kPlcSession) {}
  RobotParams robot;
  PlcStandin standin;
  Bridge bridge;
  std::int64_t t = 1'000'000'000;
  link::FeedbackFrame last;
  int replies = 0;
  /// Sends a frame now; true when it was answered (the reply decoded into `last`).
  bool send(std::uint32_t flags, std::array<double, 3> v = {}) {
    const auto b = bridge.frame(flags, v);
    return deliver(b);
  }
  bool deliver(const std::vector<std::uint8_t>& b) {
    std::uint8_t reply[link::kFeedbackSize];
    const std::size_t n = standin.onDatagram(t, b.data(), b.size(), true, reply);
    if (n == 0) return false;
    EXPECT_EQ(link::decode(reply, n, &last), link::Receipt::kAccepted);
    ++replies;
    return true;
  }
  /// Runs for `seconds`, commanding every 4 ms (flags < 0: silent).
  void run(double seconds, int flags, std::array<double, 3> v = {}) {
    const int steps = static_cast<int>(std::lround(seconds * 1000));
    for (int i = 0; i < steps; ++i) {
      t += kMs;
      if (flags >= 0 && i % 4 == 0) send(static_cast<std::uint32_t>(flags), v);
      standin.step(t);
    }
  }
};

TEST(PlcStandin, AnEnabledCommandIsFollowedAndTheEncodersSayHowFar) {
  Fixture x;
  ASSERT_TRUE(x.send(0));
  EXPECT_EQ(x.last.status, 0u);
  EXPECT_EQ(x.last.echo_session, 0xB1u);
  const std::array<double, 3> v = {3.0, 3.0, 0.0};  // straight on
  x.run(2.0, link::kFlagEnable, v);
  ASSERT_TRUE(x.send(link::kFlagEnable, v));
  EXPECT_EQ(x.last.status, link::kStatusEnabled);
  EXPECT_EQ(x.last.session, 0x0C1u);
  EXPECT_EQ(x.last.echo_sequence, x.bridge.sequence);
  EXPECT_NEAR(x.last.velocity[0], 3.0, kRateTolerance);
  EXPECT_NEAR(x.last.velocity[1], 3.0, kRateTolerance);
  EXPECT_NEAR(x.last.velocity[2], 0.0, kRateTolerance);
  // The encoders are the robot's joints; the robot went as far as the wheels rolled.
  const std::array<double, 3> e = x.standin.encoders();
  EXPECT_NEAR(x.last.position[0], e[0], kEncoderTolerance);
  EXPECT_GT(e[0], 0.9 * 3.0 * 2.0);  // less the acceleration from rest
  const Vec2 moved = x.standin.robot().configuration().p();
  EXPECT_NEAR(moved.norm(), x.robot.R * e[0], 0.01 * x.robot.R * e[0]);
  EXPECT_TRUE(x.last.flags & link::kFeedbackCasterValid);
  EXPECT_NEAR(x.last.caster_angle, wrapAngle(x.standin.robot().configuration().beta()), 1e-12);
  EXPECT_EQ(x.last.torque[0], x.standin.torque()[0]);
  EXPECT_EQ(x.last.cycle, x.standin.cycles());
}

TEST(PlcStandin, WithoutACasterEncoderCasterValidIsClear) {
  StandinSettings st;
  st.caster_encoder = false;
  Fixture x(st);
  ASSERT_TRUE(x.send(0));
  EXPECT_FALSE(x.last.flags & link::kFeedbackCasterValid);
  EXPECT_TRUE(std::isnan(x.last.caster_angle));
}

TEST(PlcStandin, RejectedDatagramsAreCountedAndNotAnswered) {
  Fixture x;
  ASSERT_TRUE(x.send(0));
  std::vector<std::uint8_t> bad = x.bridge.frame(link::kFlagEnable, {5, 5, 0});
  bad[40] ^= 0x10;  // a velocity bit: the CRC no longer matches
  EXPECT_FALSE(x.deliver(bad));
  EXPECT_FALSE(x.deliver({}));  // empty
  std::vector<std::uint8_t> dup = x.bridge.frame(0);
  EXPECT_TRUE(x.deliver(dup));
  EXPECT_FALSE(x.deliver(dup));
  const link::ReceiverCounters& k = x.standin.plc().counters();
  EXPECT_EQ(k.count(link::Receipt::kBadCrc), 1);
  EXPECT_EQ(k.count(link::Receipt::kShort), 1);
  EXPECT_EQ(k.count(link::Receipt::kDuplicate), 1);
  EXPECT_EQ(k.count(link::Receipt::kAccepted), 2);
  x.run(0.5, 0);
  EXPECT_LT(x.standin.robot().configuration().p().norm(), 1e-6);  // nothing moved it
}

// The PLC's own stop: decelerating at its limit, then the drives off; TIMEOUT latched until a
// disabled frame at rest.
TEST(PlcStandin, WithoutCommandsThePlcStopsTheRobotItself) {
  Fixture x;
  const std::array<double, 3> v = {4.0, 4.0, 0.0};
  x.run(1.5, link::kFlagEnable, v);
  // Silent: 4 rad/s at 20 rad/s^2 take 0.2 s after the 20 ms timeout, the loops settle, the
  // axes stand still for 0.1 s, the drives go off.
  x.run(1.2, -1);
  EXPECT_EQ(x.standin.plc().timeouts(), 1);
  EXPECT_EQ(x.standin.torque(), Vector3::Zero());  // stopped, then disabled
  EXPECT_LT(std::abs(x.standin.robot().rates()[kAlphaL]), PlcStandin::kStandstill);
  ASSERT_TRUE(x.send(link::kFlagEnable, v));
  EXPECT_EQ(x.last.status, link::kStatusTimeout);  // an enabled frame does not clear it
  ASSERT_TRUE(x.send(0));
  EXPECT_EQ(x.last.status, 0u);
  ASSERT_TRUE(x.send(link::kFlagEnable, v));
  EXPECT_EQ(x.last.status, link::kStatusEnabled);
}

TEST(PlcStandin, DisabledDrivesGiveNoTorque) {
  Fixture x;
  x.run(0.2, 0, {3.0, 3.0, 1.0});
  EXPECT_EQ(x.standin.torque(), Vector3::Zero());
  EXPECT_LT(x.standin.robot().configuration().p().norm(), 1e-6);
}

TEST(PlcStandin, AModelFaultIsThePlcsFaultAndTheFramesStayFinite) {
  PhysicsSettings ph;
  ph.max_speed = 0.3;  // [m/s]: driving at 0.5 m/s counts as exploding
  Fixture x({}, ph);
  x.run(2.0, link::kFlagEnable, {8.0, 8.0, 0.0});
  EXPECT_FALSE(x.standin.robot().healthy());
  ASSERT_TRUE(x.send(link::kFlagEnable, {8.0, 8.0, 0.0}));
  EXPECT_EQ(x.last.status, link::kStatusFault);
  EXPECT_EQ(x.last.faults, kFaultPhysicsModel);
  for (double p : x.last.position) EXPECT_TRUE(std::isfinite(p));
  for (double v : x.last.velocity) EXPECT_TRUE(std::isfinite(v));
  // Reset: the cause is gone; the bridge's RESET clears the latch.
  x.standin.resetPose(rest());
  ASSERT_TRUE(x.send(link::kFlagEnable | link::kFlagReset));
  EXPECT_EQ(x.last.status, link::kStatusEnabled);
  EXPECT_EQ(x.last.faults, 0u);
}

TEST(PlcStandin, PausedThePlcAnswersAndTheRobotStandsStill) {
  Fixture x;
  x.run(1.0, link::kFlagEnable, {3.0, 3.0, 0.0});
  x.standin.setPaused(true);
  const Vec2 at = x.standin.robot().configuration().p();
  const double t = x.standin.robot().time();
  x.run(0.5, link::kFlagEnable, {3.0, 3.0, 0.0});
  EXPECT_EQ(x.standin.robot().configuration().p(), at);
  EXPECT_EQ(x.standin.robot().time(), t);
  EXPECT_EQ(x.last.status, link::kStatusEnabled);
  x.standin.setPaused(false);
  x.run(0.5, link::kFlagEnable, {3.0, 3.0, 0.0});
  EXPECT_GT((x.standin.robot().configuration().p() - at).norm(), 0.1);
}

TEST(PlcStandin, AForceForAWhileMovesARobotAtRest) {
  Fixture x;
  TimedForce f;
  f.body = Body::kPlatform;
  f.force = Vec3(0, 300, 0);  // [N] sideways, beyond what the wheels' friction holds
  f.duration = 0.2;
  x.standin.applyForce(f);
  x.run(1.0, 0);
  const Vec2 p = x.standin.robot().configuration().p();
  EXPECT_GT(p.y(), 0.01);
  f.duration = 0;
  EXPECT_THROW(x.standin.applyForce(f), config::Error);
  f.duration = 1;
  f.force.x() = std::nan("");
  EXPECT_THROW(x.standin.applyForce(f), config::Error);
}

TEST(PlcStandin, AResetMovesTheRobotAndKeepsTheWheelEncoders) {
  Fixture x;
  x.run(1.0, link::kFlagEnable, {3.0, 3.0, 1.0});
  const std::array<double, 3> before = x.standin.encoders();
  x.standin.resetPose(Configuration::fromPose(2.0, -1.0, 0.5, 0.2, 0.0));
  const Configuration& c = x.standin.robot().configuration();
  EXPECT_NEAR(c.q[kX], 2.0, 1e-4);
  EXPECT_NEAR(c.q[kY], -1.0, 1e-4);
  EXPECT_NEAR(c.thetaC(), 0.2, 1e-9);
  const std::array<double, 3> after = x.standin.encoders();
  EXPECT_NEAR(after[0], before[0], kEncoderTolerance);
  EXPECT_NEAR(after[1], before[1], kEncoderTolerance);
  EXPECT_NEAR(after[2], 0.3, 1e-9);  // the platform's encoder reads the new phi
  EXPECT_THROW(x.standin.resetPose(Configuration::fromPose(std::nan(""), 0, 0, 0, 0)),
               config::Error);
}

TEST(PlcStandin, TheFaultInjectionDropsAndCorruptsItsFractions) {
  StandinSettings st;
  st.faults.drop_fraction = 0.1;
  st.faults.corrupt_fraction = 0.01;
  Fixture x(st);
  int answered = 0, corrupt = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto b = x.bridge.frame(0);
    std::uint8_t reply[link::kFeedbackSize];
    x.t += 4 * kMs;
    const std::size_t r = x.standin.onDatagram(x.t, b.data(), b.size(), true, reply);
    if (r == 0) continue;
    ++answered;
    link::FeedbackFrame f;
    if (link::decode(reply, r, &f) == link::Receipt::kBadCrc) ++corrupt;
  }
  EXPECT_NEAR(1.0 - double(answered) / n, 0.1, 0.01);
  EXPECT_NEAR(double(corrupt) / answered, 0.01, 0.003);
  EXPECT_EQ(x.standin.dropped() + x.standin.replies(), std::uint64_t(n));
  EXPECT_EQ(x.standin.corrupted(), std::uint64_t(corrupt));
  st.faults.drop_fraction = 1.5;
  EXPECT_THROW(st.validate(), config::Error);
  st.faults.drop_fraction = 0.1;
  st.faults.delay_ms = 2.0;  // a stand-in answering at once cannot delay
  EXPECT_THROW(st.validate(), config::Error);
}

TEST(PlcStandin, ARunTimeFrictionPatchChangesTheFloor) {
  Fixture x;
  FrictionPatch f;
  f.x_min = -1, f.x_max = 1, f.y_min = -1, f.y_max = 1;
  f.mu_rolling = 0.1, f.mu_lateral = 0.05;
  x.standin.addPatch(f);
  x.run(0.01, 0);
  EXPECT_DOUBLE_EQ(x.standin.robot().contacts()[0].mu_rolling, 0.1);
  EXPECT_DOUBLE_EQ(x.standin.robot().contacts()[2].mu_lateral, 0.05);
  f.x_min = 2;  // min > max
  EXPECT_THROW(x.standin.addPatch(f), config::Error);
}

TEST(StepPacer, StepsAtAbsoluteDeadlinesAndSkipsBeyondTheLag) {
  StepPacer p(0, kMs, 5 * kMs);
  std::int64_t late = 0;
  EXPECT_EQ(p.due(kMs / 2, &late), 0);  // early
  EXPECT_EQ(p.due(kMs + 30'000, &late), 1);
  EXPECT_EQ(late, 30'000);
  EXPECT_EQ(p.deadline(), 2 * kMs);  // not moved by the lateness
  EXPECT_EQ(p.due(4 * kMs + 10, &late), 3);  // three due: run them
  EXPECT_EQ(p.overruns(), 1);
  EXPECT_EQ(p.skipped(), 0);
  EXPECT_EQ(p.due(15 * kMs, &late), 5);  // eleven due, five run, six given up
  EXPECT_EQ(p.skipped(), 6);
  EXPECT_EQ(p.deadline(), 16 * kMs);
  EXPECT_THROW(StepPacer(0, kMs, kMs / 2), std::invalid_argument);
}

}  // namespace
}  // namespace odd::physics
