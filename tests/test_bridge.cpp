// The bridge's logic with a fake PLC, clock and link, finding by finding of the protocol reviews
// (docs/plc_protocol.md, version 3): what it sends in every state, how it ramps, resumes and
// stops, when it faults and how the faults clear, what it counts, how it checks LCM commands,
// that every feedback frame is handed over, and that a missed period keeps the grid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include "offset_diff_drive/link/bridge.h"

namespace odd::link {
namespace {

constexpr std::int64_t kPeriod = 4'000'000;  // [ns]
constexpr std::uint32_t kSession = 0x5E55;   // the bridge's session in these tests
constexpr double kRateTolerance = 1e-12;     // [rad/s]
constexpr double kRatioTolerance = 1e-9;     // [-] of the axis ratios during a ramp

BridgeConfig config() {
  BridgeConfig c;
  c.period_ns = kPeriod;
  c.command_timeout = 0.1;
  c.feedback_timeout = 0.1;
  c.deceleration = 10.0;
  c.stop_periods = 5;
  return c;
}

bool enabled(const link::CommandFrame& f) {
  return f.flags & link::kFlagEnable;
}
bool stopping(const link::CommandFrame& f) {
  return f.flags & link::kFlagStopping;
}
bool faulted(const link::CommandFrame& f) {
  return f.flags & link::kFlagFault;
}
bool zero(const link::CommandFrame& f) {
  return f.velocity == std::array<double, 3>{0.0, 0.0, 0.0};
}

// Largest difference of the axis ratios between two rate vectors (0: parallel, same sense).
double ratioError(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double na = std::hypot(a[0], a[1], a[2]), nb = std::hypot(b[0], b[1], b[2]);
  double e = 0;
  for (int i = 0; i < 3; ++i) e = std::max(e, std::abs(a[i] / na - b[i] / nb));
  return e;
}

// A fake PLC and publisher around one BridgeMachine: each step the PLC answers the last frame
// (unless told not to), then the machine makes the next frame.
struct Harness {
  explicit Harness(BridgeConfig c = config()) : machine(c, kSession) {}
  BridgeMachine machine;
  std::int64_t t = 1'000'000'000;  // [ns]
  std::uint32_t plc_session = 0xA1, plc_seq = 0, plc_status = link::kStatusEnabled, faults = 0;
  std::int64_t cmd_session = 0xC0, cmd_seq = 0, resets = 0;
  link::CommandFrame last;
  std::vector<link::CommandFrame> sent;
  // The axis rates the PLC measures: with lag > 0 they follow the frames as a first-order lag
  // (the fraction lag of the difference per period, as a drive's velocity loop), else as set.
  std::array<double, 3> measured{};
  double lag = 0.0;

  AxisCommand command(double left, double right, double platform, bool enable = true) {
    AxisCommand c;
    c.stamp_ns = c.received_ns = t + kPeriod;
    c.session = cmd_session;
    c.sequence = ++cmd_seq;
    c.rate = {left, right, platform};
    c.enable = enable;
    c.resets = resets;
    return c;
  }
  AxisCommand reset(double left = 0, double right = 0, double platform = 0) {
    ++resets;
    return command(left, right, platform);
  }
  std::vector<std::uint8_t> feedback() {
    link::FeedbackFrame f;
    f.session = plc_session;
    f.sequence = ++plc_seq;
    f.echo_session = last.session;
    f.echo_sequence = last.sequence;
    f.status = plc_status;
    f.faults = faults;
    if (lag > 0.0) {
      for (int i = 0; i < 3; ++i) measured[i] += lag * (last.velocity[i] - measured[i]);
    }
    f.velocity = measured;
    std::vector<std::uint8_t> b(link::kFeedbackSize);
    link::encode(f, b.data());
    return b;
  }
  link::CommandFrame step(const AxisCommand* cmd, bool with_feedback = true) {
    t += kPeriod;
    if (with_feedback) {
      const auto fb = feedback();
      FeedbackSample s;
      machine.onDatagram(t - kPeriod / 2, fb.data(), fb.size(), true, &s);
    }
    last = machine.tick(t, cmd);
    sent.push_back(last);
    return last;
  }
  link::CommandFrame step(const AxisCommand& cmd, bool with_feedback = true) {
    return step(&cmd, with_feedback);
  }
  /// Keeps commanding (left, right, platform) for n periods.
  void drive(int n, double left, double right, double platform) {
    for (int i = 0; i < n; ++i) step(command(left, right, platform));
  }
  /// Commands (left, right, platform) until the frames carry it (past the resume ramp).
  void cruise(double left, double right, double platform) {
    const std::array<double, 3> v{left, right, platform};
    for (int i = 0; i < 1000 && last.velocity != v; ++i) step(command(left, right, platform));
    ASSERT_EQ(last.velocity, v);
  }
};

// Coming out of any other state the output rises to the command by the resume ramp: one factor
// for all axes (the command's direction), the fastest at the deceleration. Returns the periods.
int expectResumeRamp(Harness& h, const std::array<double, 3>& v, double deceleration) {
  int periods = 0;
  double last = std::max({std::abs(h.last.velocity[0]), std::abs(h.last.velocity[1]),
                          std::abs(h.last.velocity[2])});
  while (h.last.velocity != v) {
    h.step(h.command(v[0], v[1], v[2]));
    const double fastest = std::max({std::abs(h.last.velocity[0]), std::abs(h.last.velocity[1]),
                                     std::abs(h.last.velocity[2])});
    EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
    EXPECT_LE(fastest - last, deceleration * 0.004 + kRateTolerance) << "a jump";
    EXPECT_LT(ratioError(h.last.velocity, v), kRatioTolerance);
    last = fastest;
    if (++periods > 1000) {
      ADD_FAILURE() << "never reached the command";
      break;
    }
  }
  return periods;
}

TEST(BridgeMachine, SendsTheCommandedRatesInItsSession) {
  Harness h;
  const link::CommandFrame first = h.step(nullptr);
  EXPECT_EQ(first.sequence, 1u);  // the session's first frame
  EXPECT_EQ(first.session, kSession);
  EXPECT_EQ(h.machine.state(), BridgeState::kStarting);
  const link::CommandFrame f = h.step(h.command(1.0, -2.0, 0.5));
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
  EXPECT_EQ(f.flags, link::kFlagEnable);
  EXPECT_EQ(f.timeout_us, 20000u);
  EXPECT_EQ(f.sequence, 2u);
  // From standstill the command is reached by the resume ramp: 2 rad/s at 10 rad/s^2.
  EXPECT_NEAR(f.velocity[1], -0.04, kRateTolerance);
  EXPECT_EQ(expectResumeRamp(h, {1.0, -2.0, 0.5}, 10.0) + 1, 50);
  // Running, a new command within the acceleration bound (50 rad/s^2) is followed as it is.
  EXPECT_EQ(h.step(h.command(1.1, -2.1, 0.6)).velocity, (std::array<double, 3>{1.1, -2.1, 0.6}));
}

// Finding 2: ENABLE only after a command that asked for it, never from a fault or a stop.
TEST(BridgeMachine, NoEnableWithoutAnEnablingCommand) {
  Harness h;
  for (int i = 0; i < 60; ++i) h.step(nullptr, /*with_feedback=*/false);  // well past 0.1 s
  EXPECT_EQ(h.machine.state(), BridgeState::kStarting);  // never heard from the PLC: not a fault
  EXPECT_STREQ(h.machine.reason(), "waiting for the PLC's first feedback");
  for (int i = 0; i < 10; ++i) h.step(nullptr);
  EXPECT_STREQ(h.machine.reason(), "waiting for the first command");
  for (int i = 0; i < 10; ++i) h.step(h.command(1.0, 1.0, 0.0, /*enable=*/false));
  EXPECT_EQ(h.machine.state(), BridgeState::kDisabled);
  for (int i = 0; i < 60; ++i) h.step(nullptr, /*with_feedback=*/false);  // feedback lost
  EXPECT_EQ(h.machine.state(), BridgeState::kFault);
  h.machine.requestStop();
  while (!h.machine.finished()) h.step(nullptr);
  for (const link::CommandFrame& f : h.sent) {
    EXPECT_FALSE(enabled(f)) << "frame " << f.sequence << " flags " << f.flags;
    EXPECT_TRUE(zero(f)) << f.sequence;
  }
  EXPECT_TRUE(stopping(h.sent.back()));
  EXPECT_TRUE(faulted(h.sent.back()));  // Finding 7: the stop frames keep FAULT
}

// Finding 3: the stale ramp keeps the axis ratios, so the robot does not turn while it stops;
// the drives stay enabled at zero (category 2) and STOPPING clears at zero (finding 7).
TEST(BridgeMachine, TheStaleRampKeepsTheDirectionAndHoldsEnabled) {
  BridgeConfig c = config();
  c.deceleration = 20.0;
  Harness h(c);
  h.cruise(10.0, -8.0, 2.0);
  const std::array<double, 3> v0 = h.last.velocity;
  int periods = 0;
  while (h.machine.state() != BridgeState::kStale) {
    h.step(nullptr);
    ASSERT_LT(++periods, 40);
  }
  EXPECT_EQ(periods, 26);  // fresh up to 0.1 s of age (25 periods), stale after
  int ramp = 1;
  while (!zero(h.last)) {
    ASSERT_TRUE(stopping(h.last)) << ramp;
    ASSERT_TRUE(enabled(h.last)) << ramp;
    ASSERT_LT(ratioError(h.last.velocity, v0), kRatioTolerance) << ramp;
    // The fastest axis falls at the deceleration: 20 rad/s^2 x 4 ms.
    EXPECT_NEAR(std::abs(h.sent[h.sent.size() - 2].velocity[0]) - std::abs(h.last.velocity[0]),
                0.08, kRateTolerance);
    h.step(nullptr);
    ASSERT_LT(++ramp, 200);
  }
  EXPECT_EQ(ramp, 125);  // all three reach zero together after 10 / 20 = 0.5 s
  h.step(nullptr);
  EXPECT_FALSE(stopping(h.last));
  EXPECT_TRUE(enabled(h.last));  // held at zero with the drives on
  EXPECT_EQ(h.machine.state(), BridgeState::kStale);
  EXPECT_GE(h.machine.counters().stale_periods, 125);
  h.step(h.command(1.0, 1.0, 0.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
  expectResumeRamp(h, {1.0, 1.0, 0.0}, 20.0);  // from zero again, not a step
}

// Findings 3 and 7: SIGTERM ramps with the ratios kept, every stop frame carries STOPPING, the
// zero frames keep ENABLE and the last one drops it.
TEST(BridgeMachine, StopRampsKeepingTheDirectionThenZeroFramesThenADisable) {
  Harness h;
  h.cruise(3.0, 1.5, -1.0);
  const std::array<double, 3> v0 = h.last.velocity;
  h.machine.requestStop();
  int ramp = 0;
  do {
    h.step(nullptr);
    EXPECT_EQ(h.machine.state(), BridgeState::kStopping);
    EXPECT_TRUE(stopping(h.last));
    EXPECT_TRUE(enabled(h.last));
    if (!zero(h.last)) {
      EXPECT_LT(ratioError(h.last.velocity, v0), kRatioTolerance);
    }
    ++ramp;
  } while (!zero(h.last));
  EXPECT_EQ(ramp, 75);  // 3 rad/s at 10 rad/s^2 = 0.3 s
  // stop_periods (5) held frames, the zero frame included, then the disable frame.
  for (int i = 0; i < 4; ++i) {
    h.step(nullptr);
    EXPECT_TRUE(zero(h.last) && enabled(h.last) && stopping(h.last)) << i;
    EXPECT_FALSE(h.machine.finished());
  }
  h.step(nullptr);
  EXPECT_TRUE(zero(h.last));
  EXPECT_EQ(h.last.flags, link::kFlagStopping);  // the disable frame
  EXPECT_TRUE(h.machine.finished());
}

TEST(BridgeMachine, ACommandWithoutEnableRampsThenDisables) {
  Harness h;
  h.cruise(2.0, 2.0, 0.0);
  const auto before = std::count_if(h.sent.begin(), h.sent.end(), stopping);
  for (int i = 0; i < 60; ++i) h.step(h.command(2.0, 2.0, 0.0, /*enable=*/false));
  EXPECT_EQ(h.machine.state(), BridgeState::kDisabled);
  EXPECT_TRUE(zero(h.last));
  EXPECT_EQ(h.last.flags, 0u);
  const auto ramp_frames = std::count_if(h.sent.begin(), h.sent.end(), stopping) - before;
  EXPECT_EQ(ramp_frames, 50);  // 2 rad/s at 10 rad/s^2, enabled throughout
  h.step(h.command(1.0, 1.0, 0.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
}

// A category 1 stop (IEC 60204-1) removes power once the stop is achieved: after the ramp the
// zero is held enabled until the feedback shows every axis below standstill_velocity, so that
// drives lagging the ramp are braked to rest rather than left to roll unpowered.
TEST(BridgeMachine, ACategory1StopDisablesOnlyOnceTheFeedbackShowsTheAxesAtRest) {
  for (const bool by_signal : {true, false}) {
    SCOPED_TRACE(by_signal ? "SIGTERM" : "a disabling command");
    Harness h;
    h.lag = 0.1;  // the drives follow with a 40 ms time constant
    h.cruise(3.0, 1.5, -1.0);
    for (int i = 0; i < 100; ++i) h.step(h.command(3.0, 1.5, -1.0));  // measured = commanded
    if (by_signal) h.machine.requestStop();
    int zeros = 0, periods = 0;
    while (enabled(h.last)) {
      const AxisCommand off = h.command(3.0, 1.5, -1.0, /*enable=*/false);
      h.step(by_signal ? nullptr : &off);
      if (zero(h.last) && enabled(h.last)) {
        ++zeros;
        EXPECT_TRUE(stopping(h.last)) << "held zero frames say STOPPING";
      }
      ASSERT_LT(++periods, 400);
    }
    // The disable frame comes with the axes at rest, and not before: the lag trails the ramp by
    // about 9 periods of its slope (0.36 rad/s) when the ramp ends, and 0.36 x 0.9^n < 0.05
    // takes n >= 19 periods more.
    EXPECT_LT(std::abs(h.measured[0]), 0.05);
    EXPECT_LT(std::abs(h.measured[1]), 0.05);
    EXPECT_LT(std::abs(h.measured[2]), 0.05);
    const auto& before = h.sent[h.sent.size() - 2];
    EXPECT_TRUE(zero(before) && enabled(before));
    EXPECT_GT(zeros, 10) << "disabled while the axes still turned";
    EXPECT_LT(zeros, 125) << "the hold ran into standstill_timeout";
    EXPECT_EQ(h.machine.finished(), by_signal);
  }
}

// The hold is bounded: axes that never come to rest (the robot pushed, an encoder stuck) are
// disabled standstill_timeout after the ramp ends.
TEST(BridgeMachine, ACategory1StopDisablesAfterStandstillTimeoutIfTheAxesNeverRest) {
  BridgeConfig c = config();
  c.standstill_timeout = 0.2;
  Harness h(c);
  h.cruise(1.0, 1.0, 0.0);
  h.measured = {0.0, 0.3, 0.0};  // one wheel keeps turning
  h.machine.requestStop();
  while (!zero(h.last)) h.step(nullptr);
  int held = 0;
  while (!h.machine.finished()) {
    h.step(nullptr);
    if (enabled(h.last)) ++held;
    ASSERT_LT(held, 200);
  }
  // 50 held frames (0.2 s of 4 ms periods), the zero frame the first of them, counted in frames
  // rather than timed on the wake-ups: the disable frame goes out 0.2 s after the zero frame.
  EXPECT_EQ(held, 49);
  EXPECT_EQ(h.last.flags, link::kFlagStopping);  // the disable frame
}

// Each stop's hold is timed from its own start: a second disabling command after running again
// holds as long as the first; SIGTERM during a hold continues it (no second 0.2 s), and a PLC
// fault during the stop ends it at once (the PLC's drives are off: nothing to hold).
TEST(BridgeMachine, EachHoldIsTimedFromItsOwnStart) {
  BridgeConfig c = config();
  c.standstill_timeout = 0.2;
  Harness h(c);
  h.measured = {0.3, 0.0, 0.0};  // never at rest
  auto heldWhileDisabling = [&] {
    h.cruise(1.0, 1.0, 0.0);
    int held = 0;
    for (int i = 0; i < 200 && (enabled(h.last) || held == 0); ++i) {
      h.step(h.command(1.0, 1.0, 0.0, /*enable=*/false));
      if (enabled(h.last) && zero(h.last)) ++held;
    }
    return held;
  };
  EXPECT_EQ(heldWhileDisabling(), 50);  // the zero frame and 0.2 s of periods in all
  EXPECT_EQ(heldWhileDisabling(), 50);  // not cut short by the first hold's start
  // SIGTERM 20 periods into a hold: the disable frame comes when the hold's 0.2 s are over.
  h.cruise(1.0, 1.0, 0.0);
  while (!zero(h.last)) h.step(h.command(1.0, 1.0, 0.0, /*enable=*/false));
  for (int i = 0; i < 20; ++i) h.step(h.command(1.0, 1.0, 0.0, /*enable=*/false));
  ASSERT_TRUE(enabled(h.last));
  h.machine.requestStop();
  int more = 0;
  while (!h.machine.finished()) {
    h.step(nullptr);
    ASSERT_LT(++more, 100);
  }
  EXPECT_EQ(more, 30);  // 50 held frames in all (21 before the signal), then the disable frame
  // A PLC fault during a stop: zero at once and no ENABLE from then on.
  Harness g;
  g.cruise(2.0, 2.0, 0.0);
  g.machine.requestStop();
  g.step(nullptr);
  ASSERT_FALSE(zero(g.last));
  g.plc_status = link::kStatusFault;
  g.step(nullptr);
  EXPECT_TRUE(zero(g.last) && !enabled(g.last) && faulted(g.last) && stopping(g.last));
  while (!g.machine.finished()) {
    g.step(nullptr);
    ASSERT_FALSE(enabled(g.last));
    ASSERT_LT(g.sent.size(), 2000u);
  }
}

// Lost feedback: a category 1 stop (the ramp, the hold bounded by time, then disabled) with
// FAULT, latched until a reset command arrives while feedback is back.
TEST(BridgeMachine, LostFeedbackRampsThenDisablesAndLatchesUntilReset) {
  Harness h;
  h.drive(3, 1.0, 1.0, 0.0);
  int silent = 0;
  while (h.machine.state() != BridgeState::kFault) {
    h.step(h.command(1.0, 1.0, 0.0), /*with_feedback=*/false);
    ASSERT_LT(++silent, 40);
  }
  // The ramp, then zero held enabled (STOPPING) for standstill_timeout, since without feedback
  // the bridge cannot see the axes at rest (a time-bounded category 1 stop), then disabled.
  int ramp = 0, hold = 0;
  for (; !zero(h.last); ++ramp) h.step(h.command(1.0, 1.0, 0.0), /*with_feedback=*/false);
  for (; enabled(h.last); ++hold) {
    EXPECT_TRUE(zero(h.last) && stopping(h.last) && faulted(h.last)) << hold;
    h.step(h.command(1.0, 1.0, 0.0), /*with_feedback=*/false);
    ASSERT_LT(hold, 200);
  }
  // Until the fault the bridge ran on (the feedback within its timeout), the resume ramp up to
  // 1 rad/s: 25 periods down at 10 rad/s^2, the first in the fault's own period.
  EXPECT_EQ(ramp, 24);
  EXPECT_EQ(hold, 125);  // the zero frame and the rest of 0.5 s of 4 ms periods
  EXPECT_EQ(h.last.flags, link::kFlagFault);
  EXPECT_EQ(h.machine.state(), BridgeState::kFault);
  EXPECT_TRUE(zero(h.last));
  EXPECT_GT(h.machine.counters().feedback_missed_periods, 50);
  // Feedback back is not enough: the fault is latched until a command asks for a reset.
  h.drive(3, 1.0, 1.0, 0.0);
  EXPECT_EQ(h.machine.state(), BridgeState::kFault);
  EXPECT_STREQ(h.machine.reason(), "feedback back: waiting for a reset command");
  h.step(h.reset(1.0, 1.0, 0.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
  expectResumeRamp(h, {1.0, 1.0, 0.0}, 10.0);
}

// Finding 4: the PLC's FAULT is a state of the bridge's own, reported and latched; only a reset
// (RESET sent to the PLC, and the PLC's answer to it clean) leaves it.
TEST(BridgeMachine, APlcFaultLatchesAndClearsOnlyThroughReset) {
  Harness h;
  h.drive(3, 5.0, -5.0, 1.0);
  h.plc_status = link::kStatusFault;
  h.faults = 0xDEADBEEF;
  h.step(h.command(5.0, -5.0, 1.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kPlcFault);
  EXPECT_TRUE(zero(h.last));
  EXPECT_EQ(h.last.flags, link::kFlagFault);  // no ENABLE, at once
  EXPECT_EQ(h.machine.status(h.t).plc_faults, 0xDEADBEEFu);
  // The PLC clears its status by itself: the bridge stays latched.
  h.plc_status = 0;
  h.faults = 0;
  h.drive(5, 5.0, -5.0, 1.0);
  EXPECT_EQ(h.machine.state(), BridgeState::kPlcFault);
  // A reset while the PLC still faults: RESET goes out once, the answer keeps the latch.
  h.plc_status = link::kStatusFault;
  h.step(h.reset(5.0, -5.0, 1.0));
  EXPECT_EQ(h.last.flags, link::kFlagFault | link::kFlagReset);
  h.step(h.command(5.0, -5.0, 1.0));
  EXPECT_EQ(h.last.flags, link::kFlagFault);
  h.step(h.command(5.0, -5.0, 1.0));
  EXPECT_STREQ(h.machine.reason(), "the PLC still reports a fault after the reset");
  EXPECT_EQ(h.machine.state(), BridgeState::kPlcFault);
  // A reset the PLC answers clean: running again.
  h.plc_status = 0;
  h.step(h.reset(5.0, -5.0, 1.0));
  EXPECT_TRUE(h.last.flags & link::kFlagReset);
  EXPECT_EQ(h.machine.state(), BridgeState::kPlcFault);
  h.step(h.command(5.0, -5.0, 1.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
  EXPECT_LT(std::abs(h.last.velocity[0]), 0.1);  // no jump to the command after the reset
  expectResumeRamp(h, {5.0, -5.0, 1.0}, 10.0);
}

TEST(BridgeMachine, APlcTimeoutLatchesLikeAFault) {
  Harness h;
  h.drive(3, 2.0, 2.0, 0.0);
  h.plc_status = link::kStatusTimeout;
  h.step(h.command(2.0, 2.0, 0.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kPlcFault);
  EXPECT_NE(std::string(h.machine.reason()).find("TIMEOUT"), std::string::npos);
  EXPECT_FALSE(enabled(h.last));  // the disabled frames clear the PLC's TIMEOUT
  h.plc_status = 0;
  h.drive(3, 2.0, 2.0, 0.0);
  EXPECT_EQ(h.machine.state(), BridgeState::kPlcFault);
  h.step(h.reset(2.0, 2.0, 0.0));
  h.step(h.command(2.0, 2.0, 0.0));
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
}

// Finding 1: a restarted PLC (new session, sequence back at 1) is followed at once, no fault.
TEST(BridgeMachine, APlcRestartResynchronisesAtOnce) {
  Harness h;
  h.plc_seq = 0x21e3;
  h.cruise(1.0, 1.0, 0.0);
  h.plc_session = 0xB2;  // restarted
  h.plc_seq = 0;
  h.plc_status = 0;  // fresh from power-up, its axes at rest
  h.step(h.command(1.0, 1.0, 0.0));
  EXPECT_LT(h.last.velocity[0], 0.1);  // the command rises again from zero ...
  EXPECT_EQ(expectResumeRamp(h, {1.0, 1.0, 0.0}, 10.0), 24);  // ... by the resume ramp
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
  const BridgeCounters& k = h.machine.counters();
  EXPECT_EQ(k.feedback.sessions, 2);
  EXPECT_EQ(k.feedback.count(link::Receipt::kAccepted), static_cast<std::int64_t>(h.sent.size()));
  EXPECT_EQ(k.feedback.count(link::Receipt::kOutOfOrder), 0);
  EXPECT_EQ(k.feedback_missed_periods, 0);
  EXPECT_EQ(h.machine.status(h.t).plc_session, 0xB2u);
}

// Finding 6: missed periods and sequence gaps are separate, and follow their definitions.
TEST(BridgeMachine, MissedPeriodsAndSequenceGapsAreCountedSeparately) {
  BridgeConfig c = config();
  c.feedback_timeout = 1.0;
  Harness h(c);
  h.drive(5, 1.0, 1.0, 0.0);
  for (int i = 0; i < 5; ++i) {  // five replies dropped, the PLC counting them
    ++h.plc_seq;
    h.step(h.command(1.0, 1.0, 0.0), /*with_feedback=*/false);
    h.step(h.command(1.0, 1.0, 0.0));
  }
  EXPECT_EQ(h.machine.counters().feedback_missed_periods, 5);
  EXPECT_EQ(h.machine.counters().feedback.sequence_gaps, 5);
  // 300 ms of silence with the PLC not counting (it did not send): 75 missed periods, no gap.
  for (int i = 0; i < 75; ++i) h.step(h.command(1.0, 1.0, 0.0), /*with_feedback=*/false);
  h.step(h.command(1.0, 1.0, 0.0));
  EXPECT_EQ(h.machine.counters().feedback_missed_periods, 80);
  EXPECT_EQ(h.machine.counters().feedback.sequence_gaps, 5);
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);  // within the 1 s timeout
}

TEST(BridgeMachine, BadDatagramsAreCountedByReasonAndNeverAccepted) {
  BridgeMachine machine(config(), kSession);
  FeedbackSample s;
  link::FeedbackFrame f;
  f.session = 0xA1;
  f.sequence = 1;
  std::vector<std::uint8_t> good(link::kFeedbackSize);
  link::encode(f, good.data());
  EXPECT_TRUE(machine.onDatagram(1, good.data(), good.size(), true, &s));
  EXPECT_FALSE(machine.onDatagram(2, good.data(), good.size(), true, &s));  // duplicate
  EXPECT_FALSE(machine.onDatagram(3, good.data(), 0, true, &s));            // empty: short
  std::vector<std::uint8_t> bad = good;
  bad[60] ^= 1;
  EXPECT_FALSE(machine.onDatagram(4, bad.data(), bad.size(), true, &s));
  EXPECT_FALSE(machine.onDatagram(5, good.data(), good.size(), false, &s));
  const link::ReceiverCounters& k = machine.counters().feedback;
  EXPECT_EQ(k.count(link::Receipt::kAccepted), 1);
  EXPECT_EQ(k.count(link::Receipt::kDuplicate), 1);
  EXPECT_EQ(k.count(link::Receipt::kShort), 1);
  EXPECT_EQ(k.count(link::Receipt::kBadCrc), 1);
  EXPECT_EQ(k.count(link::Receipt::kForeign), 1);
}

TEST(BridgeMachine, TheEchoGivesTheLatencyOnlyForOurOwnSession) {
  Harness h;
  h.drive(3, 1.0, 1.0, 0.0);
  FeedbackSample s;
  auto fb = h.feedback();
  ASSERT_TRUE(h.machine.onDatagram(h.t + kPeriod / 4, fb.data(), fb.size(), true, &s));
  EXPECT_NEAR(s.latency_ms, 1.0, 1e-9);  // a quarter period after the frame went out
  h.last.session = 0x0DD;                // the echo of another bridge's frame
  fb = h.feedback();
  ASSERT_TRUE(h.machine.onDatagram(h.t + kPeriod / 4, fb.data(), fb.size(), true, &s));
  EXPECT_EQ(s.latency_ms, -1.0);
}

// Finding 8: LCM commands are checked; duplicates and old ones are dropped, a second publisher
// is refused while the first is live, a restarted publisher (new session, sequence from 1) is
// not locked out once the old one is stale, and the age decides staleness.
TEST(CommandFilter, DropsDuplicatesAndOldCommandsAndFollowsARestartedPublisher) {
  BridgeConfig c = config();
  CommandFilter filter(c);
  const std::int64_t now = 5'000'000'000;
  AxisCommand cmd;
  cmd.stamp_ns = now - 1'000'000;
  cmd.session = 42;
  cmd.sequence = 100;
  cmd.rate = {1.0, 1.0, 0.0};
  EXPECT_EQ(filter.check(&cmd, false, now), CommandVerdict::kAccepted);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(filter.check(&cmd, false, now), CommandVerdict::kDuplicate);
  cmd.sequence = 99;
  EXPECT_EQ(filter.check(&cmd, false, now), CommandVerdict::kOld);
  cmd.sequence = 101;
  EXPECT_EQ(filter.check(&cmd, false, now), CommandVerdict::kAccepted);
  AxisCommand other = cmd;  // a second publisher while the first is live: refused
  other.session = 44;
  other.sequence = 1;
  EXPECT_EQ(filter.check(&other, false, now), CommandVerdict::kOld);
  // The publisher restarted: a new session, sequence from 1, once the old one is stale.
  const std::int64_t later = now + 150'000'000;
  AxisCommand restarted = cmd;
  restarted.session = 43;
  restarted.sequence = 1;
  restarted.stamp_ns = later - 1'000'000;
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kAccepted);
  cmd.sequence = 102;  // the old publisher's late message
  cmd.stamp_ns = later - 2'000'000;
  EXPECT_EQ(filter.check(&cmd, false, later), CommandVerdict::kOld);
  restarted.sequence = 2;
  restarted.stamp_ns = 0;  // utime 0 was accepted by version 1
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kBadTime);
  restarted.stamp_ns = later + 1;  // another computer's clock: later by any amount
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kBadTime);
  restarted.stamp_ns = later - 200'000'000;  // 0.2 s old, timeout 0.1 s
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kExpired);
  restarted.stamp_ns = later;
  restarted.rate[1] = std::nan("");
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kNonFinite);
  restarted.rate[1] = 31.0;  // beyond 30 rad/s
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kRange);
  restarted.rate[1] = -30.0;
  EXPECT_EQ(filter.check(&restarted, false, later), CommandVerdict::kAccepted);
  const CommandCounters& k = filter.counters();
  EXPECT_EQ(k.count(CommandVerdict::kAccepted), 4);
  EXPECT_EQ(k.count(CommandVerdict::kDuplicate), 7);
  EXPECT_EQ(k.count(CommandVerdict::kOld), 3);
  EXPECT_EQ(k.count(CommandVerdict::kBadTime), 2);
  EXPECT_EQ(k.count(CommandVerdict::kExpired), 1);
  EXPECT_EQ(k.count(CommandVerdict::kNonFinite), 1);
  EXPECT_EQ(k.count(CommandVerdict::kRange), 1);
  EXPECT_EQ(k.sessions, 2);
}

// A reset survives being overwritten by a newer command before the loop reads it: the LCM side
// (CommandFilter) counts the resets it accepts and every command carries the count.
TEST(BridgeMachine, AResetSurvivesBeingOverwrittenInTheHandOver) {
  Harness h;
  h.drive(3, 1.0, 1.0, 0.0);
  for (int i = 0; i < 40; ++i) h.step(h.command(1.0, 1.0, 0.0), /*with_feedback=*/false);
  ASSERT_EQ(h.machine.state(), BridgeState::kFault);
  h.drive(2, 1.0, 1.0, 0.0);
  ASSERT_EQ(h.machine.state(), BridgeState::kFault);
  CommandFilter filter(config());
  LatestValue<AxisCommand> mailbox;
  AxisCommand reset = h.command(1.0, 1.0, 0.0), after = h.command(1.0, 1.0, 0.0);
  ASSERT_EQ(filter.check(&reset, /*reset=*/true, h.t + kPeriod), CommandVerdict::kAccepted);
  mailbox.write(reset);
  ASSERT_EQ(filter.check(&after, /*reset=*/false, h.t + kPeriod), CommandVerdict::kAccepted);
  mailbox.write(after);  // overwrites the reset before the loop reads
  EXPECT_EQ(mailbox.overwritten(), 1u);
  AxisCommand taken;
  ASSERT_TRUE(mailbox.read(&taken));
  EXPECT_EQ(taken.resets, 1);
  h.step(&taken);
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
}

// The flags follow the state table in every state, over random sequences of events: no ENABLE
// before an enabling command, never ENABLE with a fault or stop alone, zero velocity without
// ENABLE, FAULT exactly in the fault states, RESET only in plc_fault, ramps parallel.
TEST(BridgeMachine, TheFlagsFollowTheStateTableInEveryState) {
  std::mt19937 gen(7);
  std::uniform_int_distribution<int> event(0, 11);
  std::uniform_real_distribution<double> rate(-6.0, 6.0);
  int states_seen[7] = {};
  for (int run = 0; run < 40; ++run) {
    Harness h;
    if (run % 2) h.lag = 0.1;  // drives that lag the frames: the category 1 holds take time
    bool ever_enabled = false, feedback = true;
    std::array<double, 3> v{rate(gen), rate(gen), rate(gen)};
    link::CommandFrame prev;
    BridgeState prev_state = BridgeState::kStarting;
    int last_reset = -10;
    for (int k = 0; k < 1500; ++k) {
      const int e = event(gen);
      // The stop sequence takes at most 150 periods of ramp (6 rad/s at 10 rad/s^2) and 126 of
      // hold (standstill_timeout) of the 300 left.
      if (k == 1200) h.machine.requestStop();
      if (e == 0) v = {rate(gen), rate(gen), rate(gen)};
      if (k % 50 == 0 && event(gen) < 4) feedback = !feedback;
      if (k % 97 == 0 && event(gen) < 4) h.plc_status ^= link::kStatusFault;
      if (k % 89 == 0 && event(gen) < 3) h.plc_status ^= link::kStatusTimeout;
      AxisCommand cmd;
      const bool send = e < 9 && (k / 100) % 3 != 2;  // long gaps make commands stale
      if (send) cmd = e == 4 ? h.reset(v[0], v[1], v[2]) : h.command(v[0], v[1], v[2], e != 5);
      if (send && cmd.enable) ever_enabled = true;
      if (send && e == 4) last_reset = k;
      const link::CommandFrame f = h.step(send ? &cmd : nullptr, feedback);
      const BridgeState s = h.machine.state();
      ++states_seen[static_cast<int>(s)];
      const std::string at = "run " + std::to_string(run) + " period " + std::to_string(k) +
                             " state " + toString(s) + " flags " + std::to_string(f.flags);
      if (enabled(f)) {
        ASSERT_TRUE(ever_enabled) << at;
        ASSERT_TRUE(s == BridgeState::kRunning || enabled(prev)) << at;  // set only by running
      } else {
        ASSERT_TRUE(zero(f)) << at;
      }
      if (s == BridgeState::kStopping) {
        if (faulted(prev) && k - last_reset > 2) {
          ASSERT_TRUE(faulted(f)) << at;  // a latched fault persists unless reset
        }
      } else {
        ASSERT_EQ(faulted(f), s == BridgeState::kFault || s == BridgeState::kPlcFault) << at;
      }
      if (f.flags & link::kFlagReset) {
        ASSERT_EQ(s, BridgeState::kPlcFault) << at;
      }
      if (s == BridgeState::kPlcFault) {
        ASSERT_TRUE(zero(f) && !enabled(f)) << at;
      }
      if (s == BridgeState::kStopping) {
        ASSERT_TRUE(stopping(f)) << at;
      }
      if (stopping(f) && s != BridgeState::kStopping) {
        ASSERT_TRUE(s == BridgeState::kStale || s == BridgeState::kDisabled ||
                    s == BridgeState::kFault)
            << at;
      }
      if (stopping(f) && !zero(f) && !zero(prev)) {
        ASSERT_LT(ratioError(f.velocity, prev.velocity), kRatioTolerance) << at;
      }
      if (s == BridgeState::kRunning) {
        ASSERT_EQ(f.flags, link::kFlagEnable) << at;
      }
      // What a PLC may rely on: between two frames no rate changes by more than the larger of
      // acceleration (50 rad/s^2) and deceleration times the period, but to zero at once.
      if (!zero(f)) {
        double change = 0;
        for (int i = 0; i < 3; ++i) change = std::max(change, std::abs(f.velocity[i] - prev.velocity[i]));
        ASSERT_LE(change, 50.0 * 0.004 + 1e-9) << at;
      }
      // Out of any stop the output rises by the resume ramp, never in one step.
      if (s == BridgeState::kRunning && prev_state != BridgeState::kRunning) {
        auto fastest = [](const std::array<double, 3>& v) {
          return std::max({std::abs(v[0]), std::abs(v[1]), std::abs(v[2])});
        };
        ASSERT_LE(fastest(f.velocity), fastest(prev.velocity) + 10.0 * 0.004 + 1e-9) << at;
      }
      prev_state = s;
      prev = f;
      if (h.machine.finished()) break;
    }
    ASSERT_TRUE(h.machine.finished()) << "run " << run;
    ASSERT_FALSE(enabled(h.last));
  }
  for (int i = 0; i < 7; ++i) EXPECT_GT(states_seen[i], 0) << toString(static_cast<BridgeState>(i));
}

// Fakes for the loop: time advances only by sleeping; a chosen wake-up is late.
class FakeClock : public Clock {
 public:
  std::int64_t now() override { return t_; }
  void sleepUntil(std::int64_t t) override {
    t_ = std::max(t_, t);
    if (++sleeps_ == late_at_) t_ += late_by_;
  }
  std::int64_t t_ = 1'000'000'000;
  int sleeps_ = 0, late_at_ = -1;
  std::int64_t late_by_ = 0;
};

class FakeLink : public Link {
 public:
  void send(const std::uint8_t* d, std::size_t n) override {
    link::CommandFrame f;
    ASSERT_EQ(link::decode(d, n, &f), link::Receipt::kAccepted);
    sent.push_back(f);
    sent_at.push_back(clock->now());
  }
  bool receive(std::uint8_t*, std::size_t, std::size_t*, bool*, std::int64_t*) override {
    return false;
  }
  FakeClock* clock = nullptr;
  std::vector<link::CommandFrame> sent;
  std::vector<std::int64_t> sent_at;
};

TEST(BridgeLoop, AMissedPeriodKeepsTheGridWithoutCatchUp) {
  BridgeConfig c = config();
  c.feedback_timeout = 10.0;  // no feedback in this test
  BridgeMachine machine(c, kSession);
  FakeClock clock;
  clock.late_at_ = 10;
  clock.late_by_ = 3 * kPeriod + kPeriod / 2;  // wake 3.5 periods late once
  Mailboxes mail;
  std::atomic<bool> stop{false};
  // Run the loop until 40 frames have gone out, then ask it to stop.
  class CountingLink : public FakeLink {
   public:
    std::atomic<bool>* stop = nullptr;
    void send(const std::uint8_t* d, std::size_t n) override {
      FakeLink::send(d, n);
      if (sent.size() == 40) stop->store(true);
    }
  } counting;
  counting.clock = &clock;
  counting.stop = &stop;
  runBridgeLoop(machine, clock, counting, mail, stop, kPeriod);
  EXPECT_EQ(machine.counters().deadline_misses, 3);
  // Every frame but the late one went out on the grid; none twice in one period.
  const std::int64_t start = counting.sent_at.front();
  for (size_t i = 1; i < counting.sent_at.size(); ++i) {
    EXPECT_GE(counting.sent_at[i] - counting.sent_at[i - 1], kPeriod / 2) << i;
    if (i != 9) {
      EXPECT_EQ((counting.sent_at[i] - start) % kPeriod, 0) << i;
    }
  }
  EXPECT_TRUE(machine.finished());
  BridgeStatus s;
  ASSERT_TRUE(mail.status.read(&s));
  EXPECT_EQ(s.counters.deadline_misses, 3);
  EXPECT_NEAR(s.lateness_total[4], 3.5 * kPeriod * 1e-3, 1.0);  // [us]
  EXPECT_EQ(s.lateness_total[0], 0.0);
}

TEST(BridgeLoop, AStateChangeIsPublishedAtOnceNotOnTheSecond) {
  BridgeConfig c = config();
  c.feedback_timeout = 10.0;  // no feedback in this test
  BridgeMachine machine(c, kSession);
  FakeClock clock;
  Mailboxes mail;
  std::atomic<bool> stop{false};
  // Asks for a stop after 20 frames (80 ms) and notes every status the loop hands over.
  class WatchingLink : public FakeLink {
   public:
    std::atomic<bool>* stop = nullptr;
    Mailboxes* mail = nullptr;
    std::vector<std::pair<size_t, BridgeState>> statuses;  // (frames sent before it, its state)
    void send(const std::uint8_t* d, std::size_t n) override {
      BridgeStatus s;
      if (mail->status.read(&s)) statuses.emplace_back(sent.size(), s.state);
      FakeLink::send(d, n);
      if (sent.size() == 20) stop->store(true);
    }
  } link;
  link.clock = &clock;
  link.stop = &stop;
  link.mail = &mail;
  runBridgeLoop(machine, clock, link, mail, stop, kPeriod);
  ASSERT_TRUE(machine.finished());
  // The first status goes out in the first period (a listener started with the bridge need not
  // wait a second); the stop request is seen at frame 21, whose tick enters STOPPING; its status
  // is handed over in that period and read before frame 22 goes out: 84 ms in.
  ASSERT_EQ(link.statuses.size(), 2u);
  EXPECT_EQ(link.statuses[0].second, BridgeState::kStarting);
  EXPECT_EQ(link.statuses[0].first, 1u);
  EXPECT_EQ(link.statuses[1].second, BridgeState::kStopping);
  EXPECT_EQ(link.statuses[1].first, 21u);
  BridgeStatus last;
  ASSERT_TRUE(mail.status.read(&last));  // and the final one, on finishing
  EXPECT_EQ(last.state, BridgeState::kStopping);
}

// Finding 2 of version 2: two feedback frames in one period were both accepted but one was
// published. Every accepted frame goes into the queue, in order; a full queue is counted.
TEST(BridgeLoop, EveryAcceptedFeedbackFrameIsHandedOverInOrder) {
  BridgeConfig c = config();
  c.feedback_timeout = 10.0;
  BridgeMachine machine(c, kSession);
  FakeClock clock;
  Mailboxes mail;
  std::atomic<bool> stop{false};
  // A PLC that answers every frame twice (a late reply sharing a period with the next one).
  class TwiceLink : public FakeLink {
   public:
    std::atomic<bool>* stop = nullptr;
    std::vector<std::vector<std::uint8_t>> waiting;
    std::uint32_t seq = 0;
    int periods = 0;
    void send(const std::uint8_t* d, std::size_t n) override {
      FakeLink::send(d, n);
      for (int i = 0; i < 2; ++i) {
        link::FeedbackFrame f;
        f.session = 0xA1;
        f.sequence = ++seq;
        f.echo_session = sent.back().session;
        f.echo_sequence = sent.back().sequence;
        std::vector<std::uint8_t> b(link::kFeedbackSize);
        link::encode(f, b.data());
        waiting.push_back(b);
      }
      if (++periods == limit) stop->store(true);
    }
    bool receive(std::uint8_t* buf, std::size_t, std::size_t* n, bool* from_peer,
                 std::int64_t* arrival) override {
      if (waiting.empty()) return false;
      std::copy(waiting.front().begin(), waiting.front().end(), buf);
      *n = waiting.front().size();
      *from_peer = true;
      *arrival = clock->now();
      waiting.erase(waiting.begin());
      return true;
    }
    int limit = 20;
  } link;
  link.clock = &clock;
  link.stop = &stop;
  runBridgeLoop(machine, clock, link, mail, stop, kPeriod);
  std::vector<std::uint32_t> published;
  FeedbackSample fb;
  while (mail.feedback.pop(&fb)) published.push_back(fb.frame.sequence);
  const std::int64_t accepted = machine.counters().feedback.count(link::Receipt::kAccepted);
  ASSERT_GE(accepted, 40);
  EXPECT_EQ(static_cast<std::int64_t>(published.size()), accepted);
  for (size_t i = 0; i < published.size(); ++i) EXPECT_EQ(published[i], i + 1) << i;
  EXPECT_EQ(machine.counters().feedback_unpublished, 0);

  // Nobody takes them (the LCM thread starved): the queue's capacity, the rest counted.
  BridgeMachine core2(c, kSession);
  Mailboxes mail2;
  stop = false;
  link.sent.clear();
  link.waiting.clear();
  link.seq = 0;
  link.periods = 0;
  link.limit = 200;  // 400 replies for a queue of 256
  runBridgeLoop(core2, clock, link, mail2, stop, kPeriod);
  const std::int64_t accepted2 = core2.counters().feedback.count(link::Receipt::kAccepted);
  EXPECT_EQ(core2.counters().feedback_unpublished,
            accepted2 - static_cast<std::int64_t>(kFeedbackQueue));
  EXPECT_EQ(mail2.feedback.refused(), static_cast<std::uint64_t>(accepted2) - kFeedbackQueue);
}

// Hazard 5 of version 2: a step inside running went out as a step (1.5 -> 30 rad/s in one
// period). The bridge bounds every change at `acceleration`, with one factor on the change.
TEST(BridgeMachine, AStepInTheCommandIsBoundedByTheAcceleration) {
  BridgeConfig c = config();
  c.acceleration = 50.0;
  Harness h(c);
  h.cruise(1.5, 1.5, 0.0);
  int periods = 0;
  while (h.last.velocity[0] != 30.0) {
    const double before = h.last.velocity[0];
    h.step(h.command(30.0, 30.0, 0.0));
    EXPECT_LE(h.last.velocity[0] - before, 50.0 * 0.004 + kRateTolerance);
    EXPECT_EQ(h.last.velocity[0], h.last.velocity[1]);
    ASSERT_LT(++periods, 1000);
  }
  EXPECT_EQ(periods, 143);  // 28.5 rad/s at 0.2 rad/s a period, the last step shorter
  // A command within the bound is followed exactly, at once.
  h.step(h.command(29.9, 30.0, 0.1));
  EXPECT_EQ(h.last.velocity, (std::array<double, 3>{29.9, 30.0, 0.1}));
}

// The ambiguity of version 2: the resume ramp towards a command in another direction, or smaller
// than where the ramp left the axes. The output moves there in a straight line at the
// deceleration: never a jump.
TEST(BridgeMachine, TheResumeRampApproachesACommandInAnotherDirectionWithoutAJump) {
  Harness h;
  h.cruise(3.0, -2.0, 1.0);
  for (int i = 0; i < 40; ++i) h.step(nullptr);  // stale for a while: ramping down
  ASSERT_EQ(h.machine.state(), BridgeState::kStale);
  ASSERT_FALSE(zero(h.last));
  const std::array<double, 3> from = h.last.velocity, to{-0.5, 0.5, 0.0};
  int periods = 0;
  std::array<double, 3> prev = from;
  while (h.last.velocity != to) {
    h.step(h.command(to[0], to[1], to[2]));
    double change = 0;
    for (int i = 0; i < 3; ++i) change = std::max(change, std::abs(h.last.velocity[i] - prev[i]));
    EXPECT_LE(change, 10.0 * 0.004 + kRateTolerance) << periods;
    // On the straight line from `from` to `to`.
    const double u = (h.last.velocity[0] - from[0]) / (to[0] - from[0]);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(h.last.velocity[i], from[i] + u * (to[i] - from[i]), 1e-9) << i;
    }
    prev = h.last.velocity;
    ASSERT_LT(++periods, 1000);
  }
  EXPECT_EQ(h.machine.state(), BridgeState::kRunning);
}

// Finding 5 of version 2: frames without ENABLE carried -0.0 on axes whose command was
// negative. Every zero goes out as +0.0, its bits all clear.
TEST(BridgeMachine, ZeroIsSentAsPositiveZero) {
  Harness h;
  h.cruise(-2.0, -1.0, -0.5);
  for (int i = 0; i < 200; ++i) h.step(h.command(-2.0, -1.0, -0.5, /*enable=*/false));
  ASSERT_FALSE(enabled(h.last));
  int zero_frames = 0;
  for (const link::CommandFrame& f : h.sent) {
    if (!zero(f)) continue;
    ++zero_frames;
    for (double v : f.velocity) {
      std::uint64_t bits;
      std::memcpy(&bits, &v, 8);
      ASSERT_EQ(bits, 0u);
    }
  }
  EXPECT_GT(zero_frames, 100);
}

// The ambiguity of version 2: when the time-bounded hold ends (the bridge disabled 508 ms after
// the zero frame once). It is counted in frames: ceil(0.5 s / 4 ms) = 125 held frames, the zero
// frame the first, whatever the wake-ups' lateness; the disable frame is the 126th.
TEST(BridgeMachine, TheTimeBoundedHoldIsCountedInFramesNotWakeUps) {
  Harness h;
  h.measured = {0.3, 0.0, 0.0};  // never at rest
  h.cruise(1.0, 1.0, 0.0);
  std::mt19937 gen(3);
  std::uniform_int_distribution<std::int64_t> late(0, 900'000);  // [ns] of lateness
  int held = 0;
  bool ramp_done = false;
  for (int k = 0; k < 400 && (enabled(h.last) || !ramp_done); ++k) {
    h.t += late(gen);  // each wake-up late by up to 0.9 ms: off the grid
    h.step(h.command(1.0, 1.0, 0.0, /*enable=*/false));
    ramp_done = ramp_done || zero(h.last);
    if (ramp_done && enabled(h.last)) ++held;
  }
  EXPECT_EQ(held, 125);
  EXPECT_TRUE(zero(h.last) && !enabled(h.last));
}

TEST(LatestValue, HandsOverWholeValuesWithoutTearing) {
  struct Pair {
    std::int64_t a = 0, b = 0;
  };
  LatestValue<Pair> box;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::int64_t i = 1; i <= 200000; ++i) box.write({i, -i});
    done = true;
  });
  std::int64_t last = 0, reads = 0;
  Pair p;
  for (;;) {
    const bool finished = done.load();  // read before, so the final value is still taken
    if (box.read(&p)) {
      ASSERT_EQ(p.a, -p.b);  // never half old, half new
      ASSERT_GT(p.a, last);  // never an old value again
      last = p.a;
      ++reads;
    } else if (finished) {
      break;
    }
  }
  writer.join();
  EXPECT_EQ(last, 200000);
  EXPECT_GT(reads, 0);
}

TEST(BridgeConfig, RejectsBadValues) {
  BridgeConfig c = config();
  c.deceleration = std::nan("");
  EXPECT_THROW(c.validate(), config::Error);
  EXPECT_THROW(BridgeMachine(config(), 0), std::invalid_argument);  // session 0 is never valid
  c = config();
  c.plc_timeout = 0.001;  // shorter than a period
  EXPECT_THROW(c.validate(), config::Error);
  c = config();
  c.standstill_velocity = 0.0;  // nothing would ever be at rest
  EXPECT_THROW(c.validate(), config::Error);
  c = config();
  c.standstill_timeout = -0.1;
  EXPECT_THROW(c.validate(), config::Error);
  c.standstill_timeout = 0.0;  // disable at the ramp's end: allowed
  EXPECT_NO_THROW(c.validate());
}

}  // namespace
}  // namespace odd::link
