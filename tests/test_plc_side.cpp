// The PLC's end of the protocol (docs/plc_protocol.md, "The PLC's side"), as plc_emulator and
// physics_node run it: sessions, the power-up rule, following, TIMEOUT (when it is armed, and its
// clearing), FAULT and RESET, and restarts of either side against a real BridgeMachine.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "offset_diff_drive/link/bridge.h"
#include "offset_diff_drive/link/plc_side.h"

namespace odd::link {
namespace {

constexpr std::int64_t kPeriod = 4'000'000;  // [ns]
constexpr double kRatioTolerance = 1e-9;     // [-]

constexpr std::uint32_t kPlcSession = 0x0C1;

struct Bridge {
  std::uint32_t session = 0xB1, sequence = 0;
  std::uint32_t echo = kPlcSession;  // the PLC session it follows (the power-up rule)
  std::vector<std::uint8_t> frame(std::uint32_t flags, std::array<double, 3> v = {}) {
    CommandFrame f;
    f.session = session;
    f.sequence = ++sequence;
    f.flags = flags;
    f.timeout_us = 20000;
    f.echo_session = echo;
    f.velocity = v;
    std::vector<std::uint8_t> b(kCommandSize);
    encode(f, b.data());
    return b;
  }
};

struct Fixture {
  PlcSide plc{kPlcSession, 20.0};
  Bridge bridge;
  std::int64_t t = 1'000'000'000;
  bool send(std::uint32_t flags, std::array<double, 3> v = {}) {
    t += kPeriod;
    const auto b = bridge.frame(flags, v);
    const bool ok = plc.onDatagram(t, b.data(), b.size());
    plc.update(t);
    return ok;
  }
};

TEST(PlcSide, FollowsEnabledFramesAndEchoesThem) {
  Fixture x;
  EXPECT_EQ(x.plc.status(), 0u);  // power-up: drives off
  ASSERT_TRUE(x.send(0));
  EXPECT_EQ(x.plc.status(), 0u);
  ASSERT_TRUE(x.send(kFlagEnable, {1.0, -1.0, 0.5}));
  EXPECT_EQ(x.plc.status(), kStatusEnabled);
  EXPECT_EQ(x.plc.target(), (std::array<double, 3>{1.0, -1.0, 0.5}));
  const FeedbackFrame f = x.plc.reply(x.t, 7);
  EXPECT_EQ(f.session, 0x0C1u);
  EXPECT_EQ(f.sequence, 1u);  // the session's first feedback
  EXPECT_EQ(f.echo_session, 0xB1u);
  EXPECT_EQ(f.echo_sequence, 2u);
  EXPECT_EQ(f.status, kStatusEnabled);
  EXPECT_EQ(x.plc.reply(x.t, 8).sequence, 2u);
}

// TIMEOUT: the PLC stops by itself keeping the axis ratio, latches, and clears only on a frame
// without ENABLE; an ENABLE frame while latched is not followed.
TEST(PlcSide, TimeoutStopsKeepingTheRatioAndClearsOnlyOnADisabledFrame) {
  Fixture x;
  x.send(kFlagEnable, {10.0, -8.0, 2.0});
  const std::array<double, 3> v0 = x.plc.target();
  x.plc.update(x.t + 15'000'000);  // within the 20 ms timeout
  EXPECT_EQ(x.plc.status(), kStatusEnabled);
  const std::int64_t t_trip = x.t + 21'000'000;
  std::int64_t t = t_trip;
  x.plc.update(t);
  EXPECT_EQ(x.plc.status(), kStatusTimeout);
  EXPECT_EQ(x.plc.timeouts(), 1);
  // The bridge, seeing TIMEOUT, sends disabled frames at once: the ramp goes on regardless.
  x.t = t;
  ASSERT_TRUE(x.send(0));
  EXPECT_EQ(x.plc.status(), kStatusTimeout);
  EXPECT_GT(std::abs(x.plc.target()[0]), 9.0);
  t = x.t;
  int periods = 0;
  while (x.plc.target()[0] != 0.0) {
    t += kPeriod;
    const std::array<double, 3> v = x.plc.update(t);
    if (v[0] != 0.0) {
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(v[i] / v[0], v0[i] / v0[0], kRatioTolerance);
    }
    ASSERT_LT(++periods, 200);
  }
  // 10 rad/s at 20 rad/s^2 take 0.5 s from the trip (whose own update already ramps 6 ms).
  EXPECT_NEAR((t - t_trip) * 1e-9, 0.5 - 0.006, kPeriod * 1e-9);
  x.t = t;
  ASSERT_TRUE(x.send(kFlagEnable, {1.0, 1.0, 0.0}));  // the bridge is back, still enabling
  EXPECT_EQ(x.plc.status(), kStatusTimeout);
  EXPECT_EQ(x.plc.target()[0], 0.0);
  ASSERT_TRUE(x.send(0));  // at rest, a disabled frame clears TIMEOUT
  EXPECT_EQ(x.plc.status(), 0u);
  ASSERT_TRUE(x.send(kFlagEnable, {1.0, 1.0, 0.0}));
  EXPECT_EQ(x.plc.status(), kStatusEnabled);
  EXPECT_EQ(x.plc.target()[0], 1.0);
}

TEST(PlcSide, AFaultDisablesAtOnceAndClearsOnResetWhenItsCauseIsGone) {
  Fixture x;
  x.send(kFlagEnable, {3.0, 3.0, 0.0});
  x.plc.setFaultCause(0x40);
  x.plc.update(x.t);
  EXPECT_EQ(x.plc.target()[0], 0.0);
  x.send(kFlagEnable, {3.0, 3.0, 0.0});
  EXPECT_EQ(x.plc.status(), kStatusFault);
  EXPECT_EQ(x.plc.reply(x.t, 0).faults, 0x40u);
  x.send(kFlagFault | kFlagReset);  // the cause is still there
  EXPECT_EQ(x.plc.status(), kStatusFault);
  x.plc.setFaultCause(0);
  x.send(kFlagFault);  // gone, but no RESET yet
  EXPECT_EQ(x.plc.status(), kStatusFault);
  x.send(kFlagFault | kFlagReset);
  EXPECT_EQ(x.plc.status(), 0u);
  EXPECT_EQ(x.plc.reply(x.t, 0).faults, 0u);
  x.send(kFlagEnable, {3.0, 3.0, 0.0});
  EXPECT_EQ(x.plc.status(), kStatusEnabled);
}

// Hazard 3 of version 2: a PLC fresh from power-up followed the next ENABLE frame, made before
// the bridge knew of the restart. ENABLE now counts only from a frame that echoes the PLC's own
// session; others hold the drives at zero, disabled, and are counted.
TEST(PlcSide, EnableCountsOnlyFromAFrameThatEchoesThePlcsSession) {
  Fixture x;
  x.bridge.echo = 0xDEAD;  // the session of the PLC before its restart
  ASSERT_TRUE(x.send(kFlagEnable, {10.0, -8.0, 2.0}));
  EXPECT_EQ(x.plc.status(), 0u);
  EXPECT_EQ(x.plc.target(), (std::array<double, 3>{}));
  x.bridge.echo = 0;  // none yet
  ASSERT_TRUE(x.send(kFlagEnable, {10.0, -8.0, 2.0}));
  EXPECT_EQ(x.plc.status(), 0u);
  EXPECT_EQ(x.plc.enableRefused(), 2);
  x.bridge.echo = kPlcSession;
  ASSERT_TRUE(x.send(kFlagEnable, {0.08, -0.064, 0.016}));
  EXPECT_EQ(x.plc.status(), kStatusEnabled);
  EXPECT_EQ(x.plc.target()[0], 0.08);
}

// The ambiguity of version 2: TIMEOUT after a clean stop. It is armed only while the drives
// follow, so a bridge that stopped cleanly (its last frame disables) leaves a PLC that is not
// timed out, and a bridge started later finds it clean.
TEST(PlcSide, TimeoutIsArmedOnlyWhileTheDrivesFollow) {
  Fixture x;
  x.send(kFlagEnable, {1.0, 1.0, 0.0});
  x.send(0);  // the disable frame of a clean stop
  x.plc.update(x.t + 2'000'000'000);
  EXPECT_EQ(x.plc.status(), 0u);
  EXPECT_EQ(x.plc.timeouts(), 0);
  x.send(kFlagEnable, {1.0, 1.0, 0.0});  // enabled again: now it is armed
  x.plc.update(x.t + 21'000'000);
  EXPECT_EQ(x.plc.status(), kStatusTimeout);
}

// The power-up hazard closed through the whole exchange: a BridgeMachine running at 10 rad/s, the
// PLC restarts (a new session, its axes at rest). The frame made before the bridge knew is not
// followed; the bridge adopts the new session from its first reply, and the PLC then follows a
// command that rises from zero by the resume ramp: never a step.
TEST(PlcSide, APlcRestartNeverGetsAStepTheOutputRisesFromZero) {
  link::BridgeConfig cfg;
  cfg.deceleration = 20.0;
  link::BridgeMachine core(cfg, 0xB1);
  auto plc = std::make_unique<PlcSide>(kPlcSession, 20.0);
  std::int64_t t = 1'000'000'000;
  double largest_step = 0, previous = 0;
  bool restarted = false;
  int followed_after_restart = 0;
  for (int k = 0; k < 400; ++k) {
    t += kPeriod;
    if (k == 200) {
      plc = std::make_unique<PlcSide>(0x0C2, 20.0);  // power cycle
      restarted = true;
      previous = 0;
    }
    link::AxisCommand c;
    c.stamp_ns = t;
    c.session = 1;
    c.sequence = k + 1;
    c.rate = {10.0, -8.0, 2.0};
    c.enable = true;
    std::uint8_t b[kCommandSize];
    encode(core.tick(t, &c), b);
    ASSERT_TRUE(plc->onDatagram(t, b, sizeof b)) << k;
    const double followed = plc->target()[0];
    largest_step = std::max(largest_step, std::abs(followed - previous));
    previous = followed;
    if (restarted && (plc->status() & kStatusEnabled)) ++followed_after_restart;
    std::uint8_t r[kFeedbackSize];
    encode(plc->reply(t, 0), r);
    link::FeedbackSample s;
    ASSERT_TRUE(core.onDatagram(t + 100'000, r, sizeof r, true, &s)) << k;
  }
  // The resume ramp's step is 20 rad/s^2 x 4 ms; a step to the old command would be 10.
  EXPECT_LE(largest_step, 20.0 * 0.004 + 1e-12);
  EXPECT_EQ(plc->enableRefused(), 1);  // the one frame made before the bridge knew
  EXPECT_GT(followed_after_restart, 100);
  EXPECT_EQ(plc->target()[0], 10.0);
  EXPECT_EQ(core.state(), link::BridgeState::kRunning);
  EXPECT_EQ(core.counters().feedback.sessions, 2);
}

// A restarted bridge (new session, sequence from 1) is followed once the old one has been
// silent for its command timeout, and its starting frames clear the TIMEOUT its absence caused.
TEST(PlcSide, ARestartedBridgeIsFollowedWithinAFewPeriods) {
  Fixture x;
  x.bridge.sequence = 0x1234567;
  for (int i = 0; i < 10; ++i) x.send(kFlagEnable, {1.0, 1.0, 0.0});
  x.t += 500'000'000;  // the bridge died; half a second later a new one starts
  x.plc.update(x.t);
  EXPECT_EQ(x.plc.status(), kStatusTimeout);
  x.bridge = Bridge{0xB2, 0};
  // A real bridge: its BridgeMachine, whose first frames (starting) carry no ENABLE.
  link::BridgeConfig cfg;
  link::BridgeMachine core(cfg, x.bridge.session);
  std::int64_t t = x.t;
  std::uint32_t last_status = 0;
  int periods = 0;
  for (; periods < 10 && last_status != kStatusEnabled; ++periods) {
    t += kPeriod;
    link::AxisCommand c;
    c.stamp_ns = t;
    c.session = 1;
    c.sequence = periods + 1;
    c.rate = {1.0, 1.0, 0.0};
    c.enable = true;
    std::uint8_t b[kCommandSize];
    encode(core.tick(t, &c), b);
    ASSERT_TRUE(x.plc.onDatagram(t, b, sizeof b));
    std::uint8_t r[kFeedbackSize];
    encode(x.plc.reply(t, 0), r);
    last_status = x.plc.status();
    EXPECT_EQ(last_status & kStatusTimeout, 0u) << "the starting frame cleared TIMEOUT";
    link::FeedbackSample s;
    ASSERT_TRUE(core.onDatagram(t + 100'000, r, sizeof r, true, &s));
  }
  EXPECT_EQ(last_status, kStatusEnabled);
  EXPECT_LE(periods, 3);  // one disabled frame, then enabled
  EXPECT_EQ(core.state(), link::BridgeState::kRunning);
  EXPECT_EQ(x.plc.counters().sessions, 2);
  EXPECT_EQ(x.plc.counters().count(Receipt::kOutOfOrder), 0);
}

}  // namespace
}  // namespace odd::link
